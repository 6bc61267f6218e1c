//! The store test suite, run on both backends: every test below runs once on a SQLite file and
//! once on a fresh database of a real PostgreSQL server (`support/postgres.rs`).

#[path = "support/postgres.rs"]
mod pg;

use reachmap::catalogue::site::{ends_from_centre, Directions};
use reachmap::catalogue::store::{Changed, Upsert};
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
        .batch_execute(&format!("LISTEN {}", reachmap::catalogue::store::CHANNEL))
        .unwrap();
    assert!(store.create(&strip("1", "x")).unwrap());
    let mut notes = listener.notifications();
    let mut iter = notes.timeout_iter(std::time::Duration::from_secs(5));
    let note = postgres::fallible_iterator::FallibleIterator::next(&mut iter)
        .unwrap()
        .expect("a notification within 5 s");
    assert_eq!(note.payload(), "1");
}
