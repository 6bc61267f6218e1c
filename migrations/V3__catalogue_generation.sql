-- The catalogue generation (src/catalogue/store.rs): one more for every committed write of sites
-- or wind cases, with the log of what each generation changed, so a replica that is behind
-- reloads only those ids (`all`: an import, reload everything). Portable SQL, as V1.
CREATE TABLE catalogue_generation (
    singleton INTEGER PRIMARY KEY CHECK (singleton = 1),
    generation BIGINT NOT NULL
);

INSERT INTO catalogue_generation (singleton, generation) VALUES (1, 0);

CREATE TABLE catalogue_changes (
    generation BIGINT PRIMARY KEY,       -- 1, 2, ...: the generation this write made
    entity TEXT NOT NULL CHECK (entity IN ('site', 'wind_case', 'all')),
    id TEXT NOT NULL                     -- the site or wind case id; '' for `all`
);
