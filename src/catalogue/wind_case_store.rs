//! Named wind profiles in the catalogue database (`migrations/V2__wind_cases.sql`), so the wind
//! cases a ground station or an operator created survive a restart. The HTTP service writes a
//! case here before it becomes visible, and loads them all at start-up. The statements run on
//! every backend (the wind-case methods of the catalogue's `Store`).

use super::sql::{Columns, Param, Sql, StoreError};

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
    /// The id exists: nothing written by an insert; replaced by a replace.
    Exists,
    /// The store already holds the most cases allowed; nothing written.
    Full,
}

/// Store `case` inside a write transaction: a new id unless `max_cases` are stored; an existing
/// id is [`WindCaseInsert::Exists`], replaced (its knots too) only when `replace`. The checks are
/// inside the transaction, so of concurrent creators of one id exactly one succeeds and the count
/// never passes `max_cases`.
pub(super) fn insert(
    tx: &mut dyn Sql,
    case: &WindCaseRecord,
    max_cases: usize,
    replace: bool,
) -> Result<WindCaseInsert, StoreError> {
    let id = || Param::Text(case.id.clone());
    let exists = tx
        .rows(
            "SELECT EXISTS (SELECT 1 FROM wind_cases WHERE id = ?1)",
            &[id()],
        )?
        .first()
        .map(|r| r.flag(0))
        .transpose()?
        .unwrap_or(false);
    if exists {
        if !replace {
            return Ok(WindCaseInsert::Exists);
        }
        tx.execute("DELETE FROM wind_case_knots WHERE case_id = ?1", &[id()])?;
        tx.execute(
            "UPDATE wind_cases SET description = ?2 WHERE id = ?1",
            &[id(), Param::Text(case.description.clone())],
        )?;
    } else {
        let stored = tx
            .rows("SELECT COUNT(*) FROM wind_cases", &[])?
            .first()
            .map(|r| r.int(0))
            .transpose()?
            .unwrap_or(0);
        if stored >= i64::try_from(max_cases).unwrap_or(i64::MAX) {
            return Ok(WindCaseInsert::Full);
        }
        tx.execute(
            "INSERT INTO wind_cases (id, description) VALUES (?1, ?2)",
            &[id(), Param::Text(case.description.clone())],
        )?;
    }
    for (seq, k) in case.knots.iter().enumerate() {
        tx.execute(
            "INSERT INTO wind_case_knots (case_id, seq, alt_m, from_deg, speed_mps) \
             VALUES (?1, ?2, ?3, ?4, ?5)",
            &[
                id(),
                Param::Int(seq as i64),
                Param::Real(k.alt_m),
                Param::Real(k.from_deg),
                Param::Real(k.speed_mps),
            ],
        )?;
    }
    Ok(if exists {
        WindCaseInsert::Exists
    } else {
        WindCaseInsert::Created
    })
}

/// Delete a wind case and its knots inside a write transaction; `false` if there was none.
pub(super) fn delete(tx: &mut dyn Sql, id: &str) -> Result<bool, StoreError> {
    let id = Param::Text(id.into());
    tx.execute(
        "DELETE FROM wind_case_knots WHERE case_id = ?1",
        std::slice::from_ref(&id),
    )?;
    Ok(tx.execute("DELETE FROM wind_cases WHERE id = ?1", &[id])? > 0)
}

/// The stored wind cases (every one, or the one of `only`), by id, knots in ascending altitude.
pub(super) fn load(
    conn: &mut dyn Sql,
    only: Option<&str>,
) -> Result<Vec<WindCaseRecord>, StoreError> {
    let (filter, params) = match only {
        Some(id) => (" WHERE id = ?1", vec![Param::Text(id.into())]),
        None => ("", Vec::new()),
    };
    let mut cases = conn
        .rows(
            &format!("SELECT id, description FROM wind_cases{filter} ORDER BY id"),
            &params,
        )?
        .iter()
        .map(|r| {
            Ok(WindCaseRecord {
                id: r.text(0)?,
                description: r.text(1)?,
                knots: Vec::new(),
            })
        })
        .collect::<Result<Vec<_>, StoreError>>()?;
    for case in &mut cases {
        case.knots = conn
            .rows(
                "SELECT alt_m, from_deg, speed_mps FROM wind_case_knots WHERE case_id = ?1 \
                 ORDER BY seq",
                &[Param::Text(case.id.clone())],
            )?
            .iter()
            .map(|r| {
                Ok(KnotRecord {
                    alt_m: r.real(0)?,
                    from_deg: r.real(1)?,
                    speed_mps: r.real(2)?,
                })
            })
            .collect::<Result<_, StoreError>>()?;
    }
    Ok(cases)
}
