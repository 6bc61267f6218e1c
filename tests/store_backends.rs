//! The store test suite, run on both backends: every test below runs once on a SQLite file and
//! once on a fresh database of a real PostgreSQL server (`support/postgres.rs`).

#[path = "support/postgres.rs"]
mod pg;

use reachmap::catalogue::site::{ends_from_centre, Directions};
use reachmap::catalogue::store::{CatchUpRows, Changed, Upsert, CHANGE_LOG_GENERATIONS};
use reachmap::catalogue::wind_case_store::{KnotRecord, WindCaseInsert, WindCaseRecord};
use reachmap::catalogue::{Database, Elevation, Site, SiteKind, StoreError, SurfaceClass};
use reachmap::geodesy::LatLon;

/// Run `test` on a SQLite file and on a PostgreSQL database, each empty.
fn on_both(test: impl Fn(&Database)) {
    let dir = tempfile::tempdir().unwrap();
    test(&Database::Sqlite(dir.path().join("c.db")));
    test(&Database::Postgres(pg::fresh_database()));
}

fn strip(source_id: &str, name: &str) -> Site {
    Site {
        id: Site::make_id("test", source_id),
        name: name.into(),
        source: "test".into(),
        source_id: source_id.into(),
        kind: SiteKind::Field,
        ends: ends_from_centre(
            // Digits a 4-byte float would lose: the column must be 8 bytes on both backends.
            LatLon::new(52.912_345_678_901_23, -1.109_876_543_210_98),
            0.5,
            600.0,
            ["A".into(), "B".into()],
            Elevation::catalogue(Some(40.25)),
        ),
        length_m: Some(600.0),
        width_m: None,
        surface: SurfaceClass::Grass,
        surface_raw: None,
        lighted: false,
        closed: true,
        directions: Directions::FirstToSecond,
        approximate: true,
        polygon: Some(vec![
            LatLon::new(52.9, -1.1),
            LatLon::new(52.91, -1.1),
            LatLon::new(52.91, -1.09),
        ]),
    }
}

fn case(id: &str) -> WindCaseRecord {
    WindCaseRecord {
        id: id.to_string(),
        description: "forecast 12Z".to_string(),
        knots: vec![
            KnotRecord {
                alt_m: 0.0,
                from_deg: 250.0,
                speed_mps: 5.0,
            },
            KnotRecord {
                alt_m: 610.0,
                from_deg: 270.0,
                speed_mps: 9.5,
            },
        ],
    }
}

#[test]
fn sites_round_trip_exactly_and_an_upsert_replaces_in_place() {
    on_both(|db| {
        let mut store = db.open().unwrap();
        let mut tx = store.begin_import().unwrap();
        assert_eq!(tx.upsert(&strip("1", "first")).unwrap(), Upsert::Inserted);
        tx.commit().unwrap();
        assert_eq!(
            store.upsert(&strip("1", "renamed")).unwrap(),
            Upsert::Updated
        );
        assert_eq!(store.count().unwrap(), 1, "{db}");
        assert_eq!(
            store.site("test:1").unwrap().unwrap(),
            strip("1", "renamed"),
            "{db}"
        );
        assert_eq!(store.all_sites().unwrap(), vec![strip("1", "renamed")]);
        assert_eq!(store.site("test:2").unwrap(), None);
    });
}

#[test]
fn a_dropped_import_rolls_back_and_makes_no_generation() {
    on_both(|db| {
        let mut store = db.open().unwrap();
        {
            let mut tx = store.begin_import().unwrap();
            tx.upsert(&strip("1", "x")).unwrap();
        }
        assert_eq!(store.count().unwrap(), 0, "{db}");
        assert_eq!(store.generation().unwrap(), 0, "{db}");
    });
}

#[test]
fn every_committed_write_is_one_generation_and_says_what_it_changed() {
    on_both(|db| {
        let mut store = db.open().unwrap();
        assert_eq!(store.generation().unwrap(), 0);
        let mut tx = store.begin_import().unwrap();
        tx.upsert(&strip("1", "a")).unwrap();
        tx.upsert(&strip("2", "b")).unwrap();
        tx.commit().unwrap();
        assert!(store.create(&strip("3", "c")).unwrap());
        assert!(!store.create(&strip("3", "again")).unwrap(), "id taken");
        assert!(store.delete("test:1").unwrap());
        assert!(!store.delete("test:1").unwrap(), "gone already");
        assert_eq!(
            store.insert_wind_case(&case("w"), 9).unwrap(),
            WindCaseInsert::Created
        );
        assert_eq!(
            store.insert_wind_case(&case("w"), 9).unwrap(),
            WindCaseInsert::Exists
        );
        assert!(store.delete_wind_case("w").unwrap());
        assert!(!store.delete_wind_case("w").unwrap());
        assert_eq!(
            store.generation().unwrap(),
            5,
            "{db}: refused writes make none"
        );
        let wind = || Changed::WindCase("w".into());
        assert_eq!(
            store.changes_since(0).unwrap(),
            vec![
                (1, Changed::All),
                (2, Changed::Site("test:3".into())),
                (3, Changed::Site("test:1".into())),
                (4, wind()),
                (5, wind()),
            ]
        );
        assert_eq!(store.changes_since(4).unwrap(), vec![(5, wind())]);
        assert_eq!(store.changes_since(5).unwrap(), vec![]);
        // Another connection sees the same generation.
        assert_eq!(db.open().unwrap().generation().unwrap(), 5);
    });
}

/// Ids, each with whether its row is there.
type Present = Vec<(String, bool)>;

/// Whether a catch-up reloads everything, and the ids of its sites and wind cases.
fn caught_up_ids(rows: &CatchUpRows) -> (bool, Present, Present) {
    match rows {
        CatchUpRows::All { sites, wind_cases } => (
            true,
            sites.iter().map(|s| (s.id.clone(), true)).collect(),
            wind_cases.iter().map(|c| (c.id.clone(), true)).collect(),
        ),
        CatchUpRows::Changed { sites, wind_cases } => (
            false,
            sites
                .iter()
                .map(|(id, row)| (id.clone(), row.is_some()))
                .collect(),
            wind_cases
                .iter()
                .map(|(id, row)| (id.clone(), row.is_some()))
                .collect(),
        ),
    }
}

#[test]
fn a_catch_up_reads_what_changed_and_everything_after_an_import_or_past_the_kept_log() {
    on_both(|db| {
        let mut store = db.open().unwrap();
        let mut tx = store.begin_import().unwrap();
        tx.upsert(&strip("1", "a")).unwrap();
        tx.upsert(&strip("2", "b")).unwrap();
        tx.commit().unwrap();
        let up = store.catch_up(0).unwrap();
        assert_eq!(up.generation, 1);
        let yes = |id: &str| (id.to_string(), true);
        assert_eq!(
            caught_up_ids(&up.rows),
            (true, vec![yes("test:1"), yes("test:2")], vec![]),
            "{db}: an import reloads everything"
        );
        assert!(store.create(&strip("3", "c")).unwrap());
        assert!(store.delete("test:1").unwrap());
        store.insert_wind_case(&case("w"), 9).unwrap();
        let up = store.catch_up(1).unwrap();
        assert_eq!(up.generation, 4);
        assert_eq!(
            caught_up_ids(&up.rows),
            (
                false,
                vec![("test:1".into(), false), yes("test:3")],
                vec![yes("w")]
            ),
            "{db}"
        );
        let up = store.catch_up(4).unwrap();
        assert_eq!(
            (up.generation, caught_up_ids(&up.rows)),
            (4, (false, vec![], vec![]))
        );

        // The log keeps the last CHANGE_LOG_GENERATIONS: from generation 4 on it still reaches
        // back to 4, not to 3.
        for i in 0..CHANGE_LOG_GENERATIONS {
            assert!(store.create(&strip(&format!("n{i}"), "n")).unwrap());
        }
        let newest = 4 + CHANGE_LOG_GENERATIONS;
        assert_eq!(
            store.changes_since(0).unwrap().len() as u64,
            CHANGE_LOG_GENERATIONS
        );
        let up = store.catch_up(4).unwrap();
        let (all, sites, _) = caught_up_ids(&up.rows);
        assert!(!all, "{db}");
        assert_eq!(sites.len() as u64, CHANGE_LOG_GENERATIONS);
        let up = store.catch_up(3).unwrap();
        assert_eq!(up.generation, newest);
        let (all, sites, cases) = caught_up_ids(&up.rows);
        assert!(all, "{db}: further behind than the log, everything");
        assert_eq!(sites.len() as u64, 2 + CHANGE_LOG_GENERATIONS);
        assert_eq!(cases, vec![yes("w")]);
    });
}

#[test]
fn a_catch_up_and_a_load_read_their_rows_in_the_snapshot_of_their_generation() {
    on_both(|db| {
        let mut store = db.open().unwrap();
        assert!(store.create(&strip("x", "0")).unwrap());
        let base = store.generation().unwrap();
        let writes = 150u64;
        std::thread::scope(|s| {
            // Write k names site test:x "k" and makes generation base + k.
            s.spawn(|| {
                let mut writer = db.open().unwrap();
                for k in 1..=writes {
                    writer.upsert(&strip("x", &k.to_string())).unwrap();
                }
            });
            let mut reader = db.open().unwrap();
            loop {
                let up = reader.catch_up(base - 1).unwrap();
                let CatchUpRows::Changed { sites, .. } = &up.rows else {
                    panic!("{db}: no import, no pruning");
                };
                let (_, row) = sites.first().expect("test:x changed");
                let name = &row.as_ref().expect("test:x is there").name;
                assert_eq!(
                    name,
                    &(up.generation - base).to_string(),
                    "{db}: the row of generation {}",
                    up.generation
                );
                let all = reader.load_all().unwrap();
                let x = all.sites.iter().find(|s| s.id == "test:x").expect("test:x");
                assert_eq!(
                    x.name,
                    (all.generation - base).to_string(),
                    "{db}: a load of generation {}",
                    all.generation
                );
                if up.generation == base + writes {
                    break;
                }
            }
        });
    });
}

#[test]
fn of_concurrent_creators_of_one_id_exactly_one_succeeds() {
    on_both(|db| {
        let created: usize = std::thread::scope(|s| {
            let racers: Vec<_> = (0..4)
                .map(|_| s.spawn(|| db.open().unwrap().create(&strip("9", "race")).unwrap()))
                .collect();
            racers
                .into_iter()
                .map(|r| usize::from(r.join().unwrap()))
                .sum()
        });
        assert_eq!(created, 1, "{db}");
        let mut store = db.open().unwrap();
        assert_eq!(store.count().unwrap(), 1);
        assert_eq!(store.generation().unwrap(), 1);
    });
}

#[test]
fn wind_cases_round_trip_and_ids_are_unique() {
    on_both(|db| {
        {
            let mut store = db.open().unwrap();
            let created = WindCaseInsert::Created;
            assert_eq!(store.insert_wind_case(&case("b"), 9).unwrap(), created);
            assert_eq!(store.insert_wind_case(&case("a"), 9).unwrap(), created);
            let mut other = case("a");
            other.description = "second".into();
            assert_eq!(
                store.insert_wind_case(&other, 9).unwrap(),
                WindCaseInsert::Exists,
                "id taken"
            );
        }
        let mut store = db.open().unwrap();
        assert_eq!(store.wind_cases().unwrap(), vec![case("a"), case("b")]);
        assert_eq!(store.wind_case("b").unwrap(), Some(case("b")));
        assert_eq!(store.wind_case("c").unwrap(), None);
    });
}

#[test]
fn the_wind_case_count_is_capped_and_a_deleted_case_frees_its_place_and_id() {
    on_both(|db| {
        let mut store = db.open().unwrap();
        let created = WindCaseInsert::Created;
        assert_eq!(store.insert_wind_case(&case("a"), 2).unwrap(), created);
        assert_eq!(store.insert_wind_case(&case("b"), 2).unwrap(), created);
        assert_eq!(
            store.insert_wind_case(&case("c"), 2).unwrap(),
            WindCaseInsert::Full
        );
        assert!(store.delete_wind_case("a").unwrap());
        assert!(!store.delete_wind_case("a").unwrap(), "gone already");
        assert_eq!(store.insert_wind_case(&case("c"), 2).unwrap(), created);
        let mut again = case("a");
        again.knots.truncate(1);
        assert_eq!(store.insert_wind_case(&again, 3).unwrap(), created);
        let got = store.wind_cases().unwrap();
        let ids: Vec<&str> = got.iter().map(|c| c.id.as_str()).collect();
        assert_eq!(ids, ["a", "b", "c"]);
        assert_eq!(
            got[0].knots.len(),
            1,
            "no knot of the deleted case survives"
        );
    });
}

#[test]
fn a_replaced_wind_case_keeps_only_its_new_knots_and_a_new_id_counts_against_the_cap() {
    on_both(|db| {
        let mut store = db.open().unwrap();
        assert_eq!(
            store.replace_wind_case(&case("a"), 1).unwrap(),
            WindCaseInsert::Created
        );
        let mut next = case("a");
        next.description = "forecast 18Z".into();
        next.knots.truncate(1);
        next.knots[0].speed_mps = 11.0;
        assert_eq!(
            store.replace_wind_case(&next, 1).unwrap(),
            WindCaseInsert::Exists,
            "replaced, although the store is full"
        );
        assert_eq!(
            store.replace_wind_case(&case("b"), 1).unwrap(),
            WindCaseInsert::Full
        );
        assert_eq!(store.wind_cases().unwrap(), vec![next]);
        assert_eq!(
            store.generation().unwrap(),
            2,
            "{db}: the full refusal made none"
        );
    });
}

#[test]
fn a_schema_newer_than_the_binary_is_refused_with_both_versions() {
    on_both(|db| {
        drop(db.open().unwrap());
        let future = "INSERT INTO refinery_schema_history (version, name, applied_on, checksum) \
                      VALUES (99, 'from_the_future', '2030-01-01T00:00:00Z', '0')";
        match db {
            Database::Sqlite(path) => {
                rusqlite::Connection::open(path)
                    .unwrap()
                    .execute_batch(future)
                    .unwrap();
            }
            Database::Postgres(url) => {
                postgres::Client::connect(url, postgres::NoTls)
                    .unwrap()
                    .batch_execute(future)
                    .unwrap();
            }
        }
        let err = db.open().err().expect("refused");
        assert!(
            matches!(err, StoreError::SchemaNewer { database: 99, binary } if binary >= 3),
            "{db}: {err}"
        );
        assert!(err.to_string().contains("version 99"), "{err}");
    });
}

#[test]
fn postgres_a_wrong_password_or_an_unreachable_server_is_a_clear_error_without_the_password() {
    let url = pg::server_url();
    let wrong = url.replacen("reachmap:reachmap@", "reachmap:not-the-password@", 1);
    let err = Database::Postgres(wrong).open().err().expect("refused");
    let text = err.to_string();
    assert!(matches!(err, StoreError::Connect { .. }), "{text}");
    assert!(text.contains("password authentication failed"), "{text}");
    assert!(!text.contains("not-the-password"), "{text}");
    assert!(text.contains("reachmap:***@"), "{text}");

    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let away = format!("postgres://reachmap:reachmap@127.0.0.1:{port}/postgres");
    let err = Database::Postgres(away).open().err().expect("refused");
    assert!(matches!(err, StoreError::Connect { .. }), "{err}");
    assert!(err.to_string().contains("refused"), "{err}");
}

#[test]
fn postgres_a_committed_write_notifies_listeners_with_the_new_generation() {
    let url = pg::fresh_database();
    let db = Database::Postgres(url.clone());
    let mut store = db.open().unwrap();
    let mut listener = postgres::Client::connect(&url, postgres::NoTls).unwrap();
    listener
        .batch_execute(&format!("LISTEN {}", reachmap::catalogue::sql::CHANNEL))
        .unwrap();
    assert!(store.create(&strip("1", "x")).unwrap());
    let mut notes = listener.notifications();
    let mut iter = notes.timeout_iter(std::time::Duration::from_secs(5));
    let note = postgres::fallible_iterator::FallibleIterator::next(&mut iter)
        .unwrap()
        .expect("a notification within 5 s");
    assert_eq!(note.payload(), "1");
}
