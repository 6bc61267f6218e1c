//! The PostgreSQL backend of the catalogue's `Store`: the `postgres` crate (synchronous, like
//! the SQLite store, so callers use both from `spawn_blocking` the same way), one connection per
//! store, no TLS (loopback or a private network). The schema is the shared migration history in
//! PostgreSQL's spelling ([`postgres_dialect`](super::sql::postgres_dialect)); an advisory lock serialises
//! replicas that migrate one database at the same moment.

use std::time::Duration;

use bytes::BytesMut;
use postgres::types::{IsNull, ToSql, Type};
use postgres::{Client, GenericClient, NoTls};

use super::sql::{
    backend_sql, error_chain, migrate, migrations, redact_password, Backend, Dialect, Param, Sql,
    StoreError, Tx, Value, Values, CHANNEL,
};

/// How long a connection attempt may take before it is an error (a server that is away).
const CONNECT_TIMEOUT: Duration = Duration::from_secs(5);

/// The `pg_advisory_lock` key held while migrating (any constant shared by every replica).
const MIGRATION_LOCK: i64 = 0x7265_6163_686d_6170; // "reachmap"

/// A catalogue store on a PostgreSQL server.
pub struct PgStore {
    client: Client,
}

impl std::fmt::Debug for PgStore {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PgStore")
            .field("closed", &self.client.is_closed())
            .finish()
    }
}

impl PgStore {
    /// Connect to `url` (`postgres://user:password@host:port/dbname`) and apply pending
    /// migrations. A server that cannot be reached, a refused login or a bad URL is
    /// [`StoreError::Connect`] naming the URL (password hidden) and the server's reason.
    pub fn connect(url: &str) -> Result<Self, StoreError> {
        let mut client = Self::client(url)?;
        client.batch_execute(&format!("SELECT pg_advisory_lock({MIGRATION_LOCK})"))?;
        let migrated = migrate(&migrations(Dialect::Postgres)?, &mut client);
        client.batch_execute(&format!("SELECT pg_advisory_unlock({MIGRATION_LOCK})"))?;
        migrated?;
        Ok(PgStore { client })
    }

    /// A bare connection (no migration): what a replica `LISTEN`s on.
    pub fn client(url: &str) -> Result<Client, StoreError> {
        let connect_error = |reason: String| StoreError::Connect {
            database: redact_password(url),
            reason,
        };
        let mut config: postgres::Config =
            url.parse().map_err(|e| connect_error(error_chain(&e)))?;
        if config.get_connect_timeout().is_none() {
            config.connect_timeout(CONNECT_TIMEOUT);
        }
        config
            .connect(NoTls)
            .map_err(|e| connect_error(error_chain(&e)))
    }
}

/// `sql` with SQLite's `?N` placeholders spelled `$N`.
pub(super) fn placeholders(sql: &str) -> String {
    let mut out = String::with_capacity(sql.len());
    let mut chars = sql.chars().peekable();
    while let Some(c) = chars.next() {
        if c == '?' && chars.peek().is_some_and(char::is_ascii_digit) {
            out.push('$');
        } else {
            out.push(c);
        }
    }
    out
}

impl ToSql for Param {
    fn to_sql(
        &self,
        ty: &Type,
        out: &mut BytesMut,
    ) -> Result<IsNull, Box<dyn std::error::Error + Sync + Send>> {
        // Integers and flags take the width of the column they are bound to.
        let int = |n: i64, out: &mut BytesMut| {
            if *ty == Type::INT4 {
                i32::try_from(n)?.to_sql(ty, out)
            } else if *ty == Type::BOOL {
                (n != 0).to_sql(ty, out)
            } else {
                n.to_sql(ty, out)
            }
        };
        match self {
            Param::Text(s) => s.to_sql(ty, out),
            Param::OptText(s) => s.to_sql(ty, out),
            Param::Real(x) => x.to_sql(ty, out),
            Param::OptReal(x) => x.to_sql(ty, out),
            Param::Flag(b) => int(i64::from(*b), out),
            Param::Int(n) => int(*n, out),
        }
    }

    fn accepts(ty: &Type) -> bool {
        [
            Type::TEXT,
            Type::VARCHAR,
            Type::FLOAT8,
            Type::INT4,
            Type::INT8,
            Type::BOOL,
        ]
        .contains(ty)
    }

    postgres::types::to_sql_checked!();
}

fn pg_params(params: &[Param]) -> Vec<&(dyn ToSql + Sync)> {
    params.iter().map(|p| p as &(dyn ToSql + Sync)).collect()
}

/// A result row as [`Values`], by the columns' PostgreSQL types.
fn pg_values(row: &postgres::Row) -> Result<Values, StoreError> {
    (0..row.len())
        .map(|i| {
            let ty = row.columns()[i].type_();
            let v = if *ty == Type::INT4 {
                row.try_get::<_, Option<i32>>(i)?
                    .map(|n| Value::Int(n.into()))
            } else if *ty == Type::INT8 {
                row.try_get::<_, Option<i64>>(i)?.map(Value::Int)
            } else if *ty == Type::BOOL {
                row.try_get::<_, Option<bool>>(i)?
                    .map(|b| Value::Int(b.into()))
            } else if *ty == Type::FLOAT8 {
                row.try_get::<_, Option<f64>>(i)?.map(Value::Real)
            } else {
                row.try_get::<_, Option<String>>(i)?.map(Value::Text)
            };
            Ok(v.unwrap_or(Value::Null))
        })
        .collect()
}

fn pg_execute(c: &mut impl GenericClient, sql: &str, params: &[Param]) -> Result<u64, StoreError> {
    Ok(c.execute(placeholders(sql).as_str(), &pg_params(params))?)
}

fn pg_rows(
    c: &mut impl GenericClient,
    sql: &str,
    params: &[Param],
) -> Result<Vec<Values>, StoreError> {
    c.query(placeholders(sql).as_str(), &pg_params(params))?
        .iter()
        .map(pg_values)
        .collect()
}

fn pg_notify(c: &mut impl GenericClient, generation: u64) -> Result<(), StoreError> {
    c.execute(
        "SELECT pg_notify($1, $2)",
        &[&CHANNEL, &generation.to_string()],
    )?;
    Ok(())
}

backend_sql! {
    conn: Client,
    tx: postgres::Transaction<'_>,
    execute: pg_execute,
    rows: pg_rows,
    notify: pg_notify,
}

impl Backend for PgStore {
    fn conn(&mut self) -> &mut dyn Sql {
        &mut self.client
    }

    fn begin(&mut self) -> Result<Box<dyn Tx + '_>, StoreError> {
        Ok(Box::new(self.client.transaction()?))
    }

    fn snapshot(&mut self) -> Result<Box<dyn Tx + '_>, StoreError> {
        Ok(Box::new(
            self.client
                .build_transaction()
                .isolation_level(postgres::IsolationLevel::RepeatableRead)
                .read_only(true)
                .start()?,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn placeholders_become_dollar_numbers_and_nothing_else_changes() {
        assert_eq!(
            placeholders("SELECT a FROM t WHERE b = ?1 AND c = ?12 AND d = '?'"),
            "SELECT a FROM t WHERE b = $1 AND c = $12 AND d = '?'"
        );
    }
}
