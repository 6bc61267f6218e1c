//! The SQL layer both catalogue backends run on: one [`Sql`] trait for a connection or a
//! transaction (statements written once, in SQLite's spelling, with `?N` placeholders), the
//! [`Backend`] a store is implemented on, typed [`Columns`] reads, the embedded migrations in
//! either [`Dialect`], and [`StoreError`], the one storage error. SQLite and PostgreSQL
//! (`store.rs`, `pg_store.rs`) and the wind-case statements build on it.

use std::path::PathBuf;

mod embedded {
    refinery::embed_migrations!("migrations");
}

/// The PostgreSQL notification channel every committed write notifies, with the new generation
/// as its payload.
pub const CHANNEL: &str = "reachmap_catalogue";

/// A storage failure.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// The database file could not be opened or created.
    #[error("cannot open database {path}: {source}")]
    Open {
        /// The database path.
        path: PathBuf,
        /// The SQLite error.
        source: rusqlite::Error,
    },
    /// The database server could not be reached or refused the login.
    #[error("cannot connect to {database}: {reason}")]
    Connect {
        /// The database URL, password hidden.
        database: String,
        /// Why, with the server's message.
        reason: String,
    },
    /// The database holds a schema version this binary does not know (a newer reachmap migrated it).
    #[error(
        "the database schema is at version {database}, newer than this binary's {binary}: \
         run a reachmap at least as new as the one that migrated it"
    )]
    SchemaNewer {
        /// The newest migration applied to the database.
        database: i64,
        /// The newest migration embedded in this binary.
        binary: i64,
    },
    /// Applying the embedded migrations failed.
    #[error("database migration failed: {0}")]
    Migration(#[from] refinery::Error),
    /// A query failed.
    #[error("database error: {0}")]
    Sql(#[from] rusqlite::Error),
    /// A PostgreSQL query failed, or the connection was lost.
    #[error("database error: {0}")]
    Postgres(String),
    /// A stored row holds a value the model does not allow (a hand-edited or foreign database).
    #[error("{entity} {id}: column {column} holds {value:?}, not one of the allowed values")]
    Corrupt {
        /// What the row is (`site`, `wind case`, `generation`).
        entity: &'static str,
        /// The row's id.
        id: String,
        /// The offending column.
        column: &'static str,
        /// The stored value.
        value: String,
    },
}

impl From<postgres::Error> for StoreError {
    fn from(e: postgres::Error) -> Self {
        StoreError::Postgres(error_chain(&e))
    }
}

/// `e` and its causes, `: `-separated (for the log; postgres errors say "db error" and keep the
/// server's message in their source).
pub fn error_chain(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        text.push_str(": ");
        text.push_str(&s.to_string());
        source = s.source();
    }
    text
}

/// `scheme://user:password@host/...` with the password replaced by `***`.
pub fn redact_password(url: &str) -> String {
    let Some((scheme, rest)) = url.split_once("://") else {
        return url.to_string();
    };
    let authority_end = rest.find('/').unwrap_or(rest.len());
    match rest[..authority_end].rfind('@') {
        Some(at) => match rest[..at].split_once(':') {
            Some((user, _password)) => format!("{scheme}://{user}:***{}", &rest[at..]),
            None => url.to_string(),
        },
        None => url.to_string(),
    }
}

/// The SQL dialect a migration or statement is written for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Dialect {
    /// SQLite: the spelling everything is written in.
    Sqlite,
    /// PostgreSQL: [`postgres_dialect`] for migrations, `$N` placeholders for statements.
    Postgres,
}

/// A migration in PostgreSQL's spelling: the SQL type `REAL` (a whole word, outside comments
/// too) becomes `DOUBLE PRECISION`, so both backends store 8-byte floats.
pub fn postgres_dialect(sql: &str) -> String {
    replace_word(sql, "REAL", "DOUBLE PRECISION")
}

/// `text` with every whole-word occurrence of `word` replaced by `by`.
fn replace_word(text: &str, word: &str, by: &str) -> String {
    let is_word = |c: char| c.is_ascii_alphanumeric() || c == '_';
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(at) = rest.find(word) {
        let before = rest[..at].chars().next_back();
        let after = rest[at + word.len()..].chars().next();
        out.push_str(&rest[..at]);
        if before.is_some_and(is_word) || after.is_some_and(is_word) {
            out.push_str(word);
        } else {
            out.push_str(by);
        }
        rest = &rest[at + word.len()..];
    }
    out.push_str(rest);
    out
}

/// The embedded migrations as a runner for `dialect`.
pub(super) fn migrations(dialect: Dialect) -> Result<refinery::Runner, StoreError> {
    let runner = embedded::migrations::runner();
    match dialect {
        Dialect::Sqlite => Ok(runner),
        Dialect::Postgres => {
            let translated = runner
                .get_migrations()
                .iter()
                .map(|m| {
                    let name = format!("V{}__{}", m.version(), m.name());
                    refinery::Migration::unapplied(&name, &postgres_dialect(m.sql().unwrap_or("")))
                })
                .collect::<Result<Vec<_>, _>>()?;
            Ok(refinery::Runner::new(&translated))
        }
    }
}

/// Apply the pending migrations of `runner` on `conn`; a database migrated by a newer binary
/// (an applied version this one does not have) is [`StoreError::SchemaNewer`].
pub(super) fn migrate<C: refinery::Migrate>(
    runner: &refinery::Runner,
    conn: &mut C,
) -> Result<(), StoreError> {
    let binary = runner
        .get_migrations()
        .iter()
        .map(|m| i64::from(m.version()))
        .max()
        .unwrap_or(0);
    match runner.run(conn) {
        Ok(_) => Ok(()),
        Err(e) => match e.kind() {
            refinery::error::Kind::MissingVersion(m) if i64::from(m.version()) > binary => {
                Err(StoreError::SchemaNewer {
                    database: i64::from(m.version()),
                    binary,
                })
            }
            _ => Err(e.into()),
        },
    }
}

/// A value bound to a statement parameter.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Param {
    /// TEXT.
    Text(String),
    /// TEXT or NULL.
    OptText(Option<String>),
    /// REAL.
    Real(f64),
    /// REAL or NULL.
    OptReal(Option<f64>),
    /// A boolean, stored as INTEGER 0/1.
    Flag(bool),
    /// INTEGER or BIGINT.
    Int(i64),
}

/// A value read from a result column.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Value {
    /// NULL.
    Null,
    /// INTEGER, BIGINT or a boolean (1/0).
    Int(i64),
    /// REAL / DOUBLE PRECISION.
    Real(f64),
    /// TEXT.
    Text(String),
}

/// One result row.
pub(super) type Values = Vec<Value>;

/// A column read did not find the type the schema promises.
fn wrong_type(column: usize, found: &Value) -> StoreError {
    StoreError::Corrupt {
        entity: "row",
        id: String::new(),
        column: "(by position)",
        value: format!("column {column}: {found:?}"),
    }
}

/// Typed reads of a row's columns by position.
pub(super) trait Columns {
    /// TEXT.
    fn text(&self, i: usize) -> Result<String, StoreError>;
    /// TEXT or NULL.
    fn opt_text(&self, i: usize) -> Result<Option<String>, StoreError>;
    /// REAL.
    fn real(&self, i: usize) -> Result<f64, StoreError>;
    /// REAL or NULL.
    fn opt_real(&self, i: usize) -> Result<Option<f64>, StoreError>;
    /// INTEGER.
    fn int(&self, i: usize) -> Result<i64, StoreError>;
    /// A boolean (INTEGER 0/1, or BOOLEAN).
    fn flag(&self, i: usize) -> Result<bool, StoreError> {
        Ok(self.int(i)? != 0)
    }
}

/// Column `i` of `row` read by `get`, or `None` when it is NULL.
fn unless_null<T>(
    row: &[Value],
    i: usize,
    get: impl Fn(&[Value], usize) -> Result<T, StoreError>,
) -> Result<Option<T>, StoreError> {
    match &row[i] {
        Value::Null => Ok(None),
        _ => get(row, i).map(Some),
    }
}

impl Columns for [Value] {
    fn text(&self, i: usize) -> Result<String, StoreError> {
        match &self[i] {
            Value::Text(s) => Ok(s.clone()),
            other => Err(wrong_type(i, other)),
        }
    }

    fn opt_text(&self, i: usize) -> Result<Option<String>, StoreError> {
        unless_null(self, i, <[Value]>::text)
    }

    fn real(&self, i: usize) -> Result<f64, StoreError> {
        match &self[i] {
            Value::Real(x) => Ok(*x),
            // SQLite stores a REAL that is a whole number as such; the column is still a float.
            Value::Int(n) => Ok(*n as f64),
            other => Err(wrong_type(i, other)),
        }
    }

    fn opt_real(&self, i: usize) -> Result<Option<f64>, StoreError> {
        unless_null(self, i, <[Value]>::real)
    }

    fn int(&self, i: usize) -> Result<i64, StoreError> {
        match &self[i] {
            Value::Int(n) => Ok(*n),
            other => Err(wrong_type(i, other)),
        }
    }
}

/// [`Sql`] for a backend's connection type and its transaction type, through the backend's
/// `execute`, `rows` and `notify` functions (each taking the connection or transaction as its
/// first argument), and [`Tx`] for the transaction type, committed by its own `commit`.
macro_rules! backend_sql {
    (conn: $conn:ty, tx: $tx:ty, execute: $execute:path, rows: $rows:path, notify: $notify:path $(,)?) => {
        backend_sql!(@sql $conn, $execute, $rows, $notify);
        backend_sql!(@sql $tx, $execute, $rows, $notify);

        impl Tx for $tx {
            fn commit(self: Box<Self>) -> Result<(), StoreError> {
                (*self).commit()?;
                Ok(())
            }
        }
    };
    (@sql $t:ty, $execute:path, $rows:path, $notify:path) => {
        impl Sql for $t {
            fn execute(&mut self, sql: &str, params: &[Param]) -> Result<u64, StoreError> {
                $execute(self, sql, params)
            }

            fn rows(&mut self, sql: &str, params: &[Param]) -> Result<Vec<Values>, StoreError> {
                $rows(self, sql, params)
            }

            fn notify(&mut self, generation: u64) -> Result<(), StoreError> {
                $notify(self, generation)
            }
        }
    };
}
pub(super) use backend_sql;

/// A connection or transaction of one backend, running statements written with `?N` placeholders.
pub(super) trait Sql {
    /// Run a statement; the rows it changed.
    fn execute(&mut self, sql: &str, params: &[Param]) -> Result<u64, StoreError>;
    /// Run a query; every row.
    fn rows(&mut self, sql: &str, params: &[Param]) -> Result<Vec<Values>, StoreError>;
    /// Tell listeners, when the transaction commits, that the catalogue is at `generation`
    /// (PostgreSQL `NOTIFY`; nothing on SQLite, which has no listeners).
    fn notify(&mut self, generation: u64) -> Result<(), StoreError>;
}

/// A backend transaction.
pub(super) trait Tx: Sql {
    /// Commit it.
    fn commit(self: Box<Self>) -> Result<(), StoreError>;
}

/// A database connection the catalogue's `Store` is implemented on.
pub(super) trait Backend: Send {
    /// The connection, outside any transaction.
    fn conn(&mut self) -> &mut dyn Sql;
    /// Begin a write transaction (holding the write lock from its start).
    fn begin(&mut self) -> Result<Box<dyn Tx + '_>, StoreError>;
    /// Begin a read-only transaction whose reads all see one snapshot of the database.
    fn snapshot(&mut self) -> Result<Box<dyn Tx + '_>, StoreError>;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_postgres_dialect_changes_only_the_real_type() {
        let sql =
            "CREATE TABLE t (a REAL NOT NULL, b REAL,\n c REALM, realty TEXT, d UNREAL, e REAL)";
        assert_eq!(
            postgres_dialect(sql),
            "CREATE TABLE t (a DOUBLE PRECISION NOT NULL, b DOUBLE PRECISION,\n c REALM, \
             realty TEXT, d UNREAL, e DOUBLE PRECISION)"
        );
    }

    #[test]
    fn every_embedded_migration_translates_and_keeps_its_version_and_name() {
        let sqlite = migrations(Dialect::Sqlite).unwrap();
        let pg = migrations(Dialect::Postgres).unwrap();
        let names = |r: &refinery::Runner| -> Vec<(i64, String)> {
            r.get_migrations()
                .iter()
                .map(|m| (i64::from(m.version()), m.name().to_string()))
                .collect()
        };
        assert_eq!(names(&sqlite), names(&pg));
        assert!(names(&sqlite).len() >= 3);
        for m in pg.get_migrations() {
            assert!(!m.sql().unwrap().contains(" REAL"), "{}", m.name());
        }
    }
}
