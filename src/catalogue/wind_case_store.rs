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

impl SqliteStore {
    /// Store a new wind case in one transaction; `false` (and nothing written) if the id exists.
    /// The transaction takes the write lock at once (`BEGIN IMMEDIATE`, waiting out the busy
    /// timeout) and the existence check is the insert itself, so of concurrent creators of one
    /// id exactly one succeeds.
    pub fn insert_wind_case(&mut self, case: &WindCaseRecord) -> Result<bool, StoreError> {
        let tx = self
            .conn
            .transaction_with_behavior(TransactionBehavior::Immediate)?;
        let inserted = tx.execute(
            "INSERT INTO wind_cases (id, description) VALUES (?1, ?2) ON CONFLICT (id) DO NOTHING",
            params![case.id, case.description],
        )?;
        if inserted == 0 {
            return Ok(false);
        }
        for (seq, k) in case.knots.iter().enumerate() {
            tx.execute(
                "INSERT INTO wind_case_knots (case_id, seq, alt_m, from_deg, speed_mps) \
                 VALUES (?1, ?2, ?3, ?4, ?5)",
                params![case.id, seq as i64, k.alt_m, k.from_deg, k.speed_mps],
            )?;
        }
        tx.commit()?;
        Ok(true)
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
            assert!(store.insert_wind_case(&case("b")).unwrap());
            assert!(store.insert_wind_case(&case("a")).unwrap());
            let mut other = case("a");
            other.description = "second".into();
            assert!(!store.insert_wind_case(&other).unwrap(), "id taken");
        }
        let store = SqliteStore::open(&path).unwrap();
        let got = store.wind_cases().unwrap();
        assert_eq!(got, vec![case("a"), case("b")]);
    }
}
