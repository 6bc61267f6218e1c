//! A real PostgreSQL server for the tests: the one `REACHMAP_TEST_PG` names (a URL whose role may
//! create databases), else a throwaway one started once per test binary by `scripts/pg.sh watch`
//! (initdb in a temporary directory, loopback, stopped when the test process ends). Never a
//! silent skip: without a server the tests that need one fail, saying how to get one.

use std::io::BufRead;
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;

/// The URL of the server's `postgres` database (an administrator connection).
pub fn server_url() -> &'static str {
    static URL: OnceLock<String> = OnceLock::new();
    URL.get_or_init(|| {
        if let Some(url) = std::env::var("REACHMAP_TEST_PG")
            .ok()
            .filter(|u| !u.is_empty())
        {
            return url;
        }
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .and_then(|l| l.local_addr())
            .expect("a free loopback port")
            .port();
        let dir = tempfile::Builder::new()
            .prefix("reachmap-pg")
            .tempdir()
            .expect("a temporary directory")
            .keep()
            .join("data");
        let script = concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/pg.sh");
        let mut child = Command::new(script)
            .arg("watch")
            .arg(&dir)
            .arg(port.to_string())
            .arg(std::process::id().to_string())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("scripts/pg.sh runs");
        let mut line = String::new();
        std::io::BufReader::new(child.stdout.take().expect("piped"))
            .read_line(&mut line)
            .expect("scripts/pg.sh prints the URL");
        // It lives as long as this process; reap it if it ends first.
        std::thread::spawn(move || child.wait());
        let url = line.trim().to_string();
        assert!(
            url.starts_with("postgres://"),
            "no PostgreSQL server for the tests: scripts/pg.sh could not start one (install \
             Debian's postgresql with scripts/setup.sh) and REACHMAP_TEST_PG is not set"
        );
        url
    })
}

/// `url` with its database name replaced by `dbname`.
pub fn with_dbname(url: &str, dbname: &str) -> String {
    let (base, _) = url.rsplit_once('/').expect("a URL with a database name");
    format!("{base}/{dbname}")
}

/// The URL of a new, empty database of its own on the test server.
pub fn fresh_database() -> String {
    static N: AtomicUsize = AtomicUsize::new(0);
    let name = format!(
        "reachmap_t{}_{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    );
    let mut admin =
        postgres::Client::connect(server_url(), postgres::NoTls).expect("the test server answers");
    admin
        .batch_execute(&format!("CREATE DATABASE {name}"))
        .expect("CREATE DATABASE");
    with_dbname(server_url(), &name)
}
