-- Named wind profiles (src/catalogue/wind_case_store.rs; HTTP `POST /v1/wind-cases`), kept across
-- restarts. Portable SQL, as V1. The built-in `calm` case is never stored.
CREATE TABLE wind_cases (
    id TEXT PRIMARY KEY,                 -- 1-64 of a-z 0-9 _ -
    description TEXT NOT NULL
);

CREATE TABLE wind_case_knots (
    case_id TEXT NOT NULL REFERENCES wind_cases (id) ON DELETE CASCADE,
    seq INTEGER NOT NULL,                -- 0, 1, ... in ascending altitude
    alt_m REAL NOT NULL,                 -- metres AMSL
    from_deg REAL NOT NULL,              -- degrees true the wind blows from
    speed_mps REAL NOT NULL,
    PRIMARY KEY (case_id, seq)
);
