//! The glide-envelope lookup tables of the service: one [`GlideTable`] per (aircraft, wind case,
//! model), built on first use (or ahead of it: every aircraft's `calm` tables at start-up, a new
//! wind case's tables when it is created) and kept for the life of the process. Wind cases are
//! immutable once created, so a table never goes stale.

use crate::flight::manoeuvre::descent::Descent;
use crate::flight::table::glide_table::{EnvelopeError, GlideTable, TableGrid};
use std::collections::HashMap;
use std::sync::{Arc, RwLock};

/// What a table is of: aircraft id, wind case id, model name (`corrected` or `paper`).
pub type TableKey = (String, String, &'static str);

/// The cache; see the module docs.
#[derive(Debug, Default)]
pub struct GlideTables {
    tables: RwLock<HashMap<TableKey, Arc<GlideTable>>>,
}

impl GlideTables {
    /// The table of `key`, whose flight is `descent` (its polar, wind, atmosphere and policy),
    /// built if absent. Building runs outside the lock (tens of milliseconds in wind); two racing
    /// builders both build and the first one stored wins.
    pub fn get_or_build(
        &self,
        key: TableKey,
        descent: &Descent,
    ) -> Result<Arc<GlideTable>, EnvelopeError> {
        if let Some(t) = self
            .tables
            .read()
            .unwrap_or_else(|p| p.into_inner())
            .get(&key)
        {
            return Ok(t.clone());
        }
        let built = Arc::new(GlideTable::for_aircraft(
            &descent.polar,
            &descent.wind,
            descent.atmosphere,
            descent.policy,
            descent.physics,
            &descent.turn_model,
            TableGrid::standard(),
        )?);
        Ok(self
            .tables
            .write()
            .unwrap_or_else(|p| p.into_inner())
            .entry(key)
            .or_insert(built)
            .clone())
    }

    /// How many tables are held.
    pub fn len(&self) -> usize {
        self.tables.read().unwrap_or_else(|p| p.into_inner()).len()
    }

    /// True when no table is held.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flight::aero::atmosphere::Atmosphere;
    use crate::flight::aero::speed_to_fly::SpeedPolicy;
    use crate::flight::aero::wind::Wind;
    use crate::flight::manoeuvre::turn::TurnModel;

    #[test]
    fn a_table_is_built_once_per_key() {
        let aircraft = crate::aircraft::resolve("c182").unwrap();
        let descent = Descent {
            polar: aircraft.polar.clone(),
            wind: Wind::Calm,
            turn_model: TurnModel::instant(aircraft.default_bank_rad),
            atmosphere: Atmosphere::Isa,
            policy: SpeedPolicy::Optimal,
            physics: crate::flight::aero::physics::Physics::SmallAngle,
        };
        let cache = GlideTables::default();
        let key = ("c182".to_string(), "calm".to_string(), "corrected");
        let a = cache.get_or_build(key.clone(), &descent).unwrap();
        let b = cache.get_or_build(key, &descent).unwrap();
        assert!(Arc::ptr_eq(&a, &b));
        assert_eq!(cache.len(), 1);
        // C182 best glide L/D (method §12 row 2) is the still-air ground glide ratio.
        assert!((a.ground_glide_ratio(1.0, 0.0) - 13.3731).abs() < 1e-3);
    }
}
