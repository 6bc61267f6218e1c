//! Named wind profiles in the catalogue database (`migrations/V2__wind_cases.sql`), so the wind
//! cases a ground station or an operator created survive a restart. The HTTP service writes a
//! case here before it becomes visible, and loads them all at start-up.

use rusqlite::{params, TransactionBehavior};

use super::store::{SqliteStore, StoreError};

/// One knot of a stored wind case: the wind at one altitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KnotRecord {
    /// Altitude, metres AMSL.
    pub alt_m: f64,
    /// Direction the wind blows from, degrees true.
    pub from_deg: f64,
    /// Speed, m/s.
    pub speed_mps: f64,
}

/// A stored wind case (validated by the caller before it is stored).
#[derive(Debug, Clone, PartialEq)]
pub struct WindCaseRecord {
    /// Identifier.
    pub id: String,
    /// Free-text description.
    pub description: String,
    /// Knots in ascending altitude.
    pub knots: Vec<KnotRecord>,
}

/// What storing a new wind case did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WindCaseInsert {
    /// Stored.
    Created,
    /// The id exists; nothing written.
    Exists,
    /// The store already holds the most cases allowed; nothing written.
    Full,
}

impl SqliteStore {
    /// Store a new wind case in one transaction unless the id exists or `max_cases` are stored.
    /// The transaction takes the write lock at once (`BEGIN IMMEDIATE`, waiting out the busy
    /// timeout) and the checks are inside it, so of concurrent creators of one id exactly one
    /// succeeds and the count never passes `max_cases`.
    pub fn insert_wind_case(
        &mut self,
        case: &WindCaseRecord,
        max_cases: usize,
    ) -> Result<WindCaseInsert, StoreError> {
        let tx = self
            .conn
            .transaction_with_behavior(TransactionBehavior::Immediate)?;
        let exists: bool = tx.query_row(
            "SELECT EXISTS (SELECT 1 FROM wind_cases WHERE id = ?1)",
            params![case.id],
            |r| r.get(0),
        )?;
        if exists {
            return Ok(WindCaseInsert::Exists);
        }
        let stored: i64 = tx.query_row("SELECT COUNT(*) FROM wind_cases", [], |r| r.get(0))?;
        if stored >= i64::try_from(max_cases).unwrap_or(i64::MAX) {
            return Ok(WindCaseInsert::Full);
        }
        tx.execute(
            "INSERT INTO wind_cases (id, description) VALUES (?1, ?2)",
            params![case.id, case.description],
        )?;
        for (seq, k) in case.knots.iter().enumerate() {
            tx.execute(
                "INSERT INTO wind_case_knots (case_id, seq, alt_m, from_deg, speed_mps) \
                 VALUES (?1, ?2, ?3, ?4, ?5)",
                params![case.id, seq as i64, k.alt_m, k.from_deg, k.speed_mps],
            )?;
        }
        tx.commit()?;
        Ok(WindCaseInsert::Created)
    }

    /// Delete a wind case and its knots in one transaction; `false` if there was none.
    pub fn delete_wind_case(&mut self, id: &str) -> Result<bool, StoreError> {
        let tx = self
            .conn
            .transaction_with_behavior(TransactionBehavior::Immediate)?;
        tx.execute(
            "DELETE FROM wind_case_knots WHERE case_id = ?1",
            params![id],
        )?;
        let deleted = tx.execute("DELETE FROM wind_cases WHERE id = ?1", params![id])?;
        tx.commit()?;
        Ok(deleted > 0)
    }

    /// Every stored wind case, by id, with its knots in ascending altitude.
    pub fn wind_cases(&self) -> Result<Vec<WindCaseRecord>, StoreError> {
        let mut cases: Vec<WindCaseRecord> = self
            .conn
            .prepare("SELECT id, description FROM wind_cases ORDER BY id")?
            .query_map([], |r| {
                Ok(WindCaseRecord {
                    id: r.get(0)?,
                    description: r.get(1)?,
                    knots: Vec::new(),
                })
            })?
            .collect::<Result<_, _>>()?;
        let mut knots = self.conn.prepare(
            "SELECT alt_m, from_deg, speed_mps FROM wind_case_knots WHERE case_id = ?1 ORDER BY seq",
        )?;
        for case in &mut cases {
            case.knots = knots
                .query_map(params![case.id], |r| {
                    Ok(KnotRecord {
                        alt_m: r.get(0)?,
                        from_deg: r.get(1)?,
                        speed_mps: r.get(2)?,
                    })
                })?
                .collect::<Result<_, _>>()?;
        }
        Ok(cases)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
    fn wind_cases_round_trip_through_a_real_file_and_ids_are_unique() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("w.db");
        {
            let mut store = SqliteStore::open(&path).unwrap();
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
        let store = SqliteStore::open(&path).unwrap();
        let got = store.wind_cases().unwrap();
        assert_eq!(got, vec![case("a"), case("b")]);
    }

    #[test]
    fn the_count_is_capped_and_a_deleted_case_frees_its_place_and_id() {
        let dir = tempfile::tempdir().unwrap();
        let mut store = SqliteStore::open(&dir.path().join("w.db")).unwrap();
        assert_eq!(
            store.insert_wind_case(&case("a"), 2).unwrap(),
            WindCaseInsert::Created
        );
        assert_eq!(
            store.insert_wind_case(&case("b"), 2).unwrap(),
            WindCaseInsert::Created
        );
        assert_eq!(
            store.insert_wind_case(&case("c"), 2).unwrap(),
            WindCaseInsert::Full
        );
        assert!(store.delete_wind_case("a").unwrap());
        assert!(!store.delete_wind_case("a").unwrap(), "gone already");
        assert_eq!(
            store.insert_wind_case(&case("c"), 2).unwrap(),
            WindCaseInsert::Created
        );
        let mut again = case("a");
        again.knots.truncate(1);
        assert_eq!(
            store.insert_wind_case(&again, 3).unwrap(),
            WindCaseInsert::Created
        );
        let got = store.wind_cases().unwrap();
        let ids: Vec<&str> = got.iter().map(|c| c.id.as_str()).collect();
        assert_eq!(ids, ["a", "b", "c"]);
        assert_eq!(
            got[0].knots.len(),
            1,
            "no knot of the deleted case survives"
        );
    }
}
