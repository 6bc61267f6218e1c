# Multi-stage build of `reachmap serve` on Debian 12 (bookworm), mirroring the README's install
# steps (scripts/setup.sh: libgdal-dev, libsqlite3-dev, pkg-config; then `cargo build --release`).
# Docker cannot run on the development machine (see README); tests/docker_build.rs replays the
# build stage without it (its COPY lines into an empty folder, then `cargo check --locked`).
#
#   docker build -f docker/Dockerfile -t reachmap .
#   docker run -p 8080:8080 -v reachmap-state:/srv/reachmap/state reachmap

FROM rust:1-bookworm AS build
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      libgdal-dev libsqlite3-dev pkg-config \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /src
# Everything the manifest names: the workspace member crates/flight and the declared bench target
# (cargo refuses a manifest whose targets are missing). tests/docker_build.rs replays this stage.
COPY Cargo.toml Cargo.lock ./
COPY crates ./crates
COPY benches ./benches
COPY src ./src
COPY migrations ./migrations
COPY web ./web
RUN cargo build --release --locked --bin reachmap

FROM debian:bookworm-slim AS runtime
# GDAL 3.6 runtime (libgdal32), SQLite, sqlite3 for the first-run check in the entrypoint, and
# the DejaVu font the footprint PNG labels use.
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      libgdal32 libsqlite3-0 sqlite3 fonts-dejavu-core ca-certificates \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --system --home /srv/reachmap reachmap
WORKDIR /srv/reachmap
COPY --from=build /src/target/release/reachmap /usr/local/bin/reachmap
COPY data ./data
COPY docker/entrypoint.sh /usr/local/bin/reachmap-entrypoint
RUN mkdir -p state && chown reachmap state
USER reachmap
ENV REACHMAP_DATA_DIR=/srv/reachmap/data \
    REACHMAP_DB=/srv/reachmap/state/reachmap.db \
    REACHMAP_BIND=0.0.0.0:8080 \
    REACHMAP_LOG_FORMAT=json
EXPOSE 8080
VOLUME ["/srv/reachmap/state"]
HEALTHCHECK --interval=10s --timeout=2s --start-period=60s \
  CMD ["sh", "-c", "exec 3<>/dev/tcp/127.0.0.1/8080 && printf 'GET /readyz HTTP/1.0\\r\\n\\r\\n' >&3 && head -1 <&3 | grep -q ' 200 '"]
STOPSIGNAL SIGTERM
ENTRYPOINT ["reachmap-entrypoint"]
