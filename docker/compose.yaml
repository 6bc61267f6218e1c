# docker compose -f docker/compose.yaml up --build
# PostgreSQL, two reachmap replicas sharing its catalogue, and nginx in front on
# http://localhost:8080 (OpenAPI: /openapi.json): the topology scripts/replicas.sh runs as
# processes on loopback (its measurements: docs/performance.md). Written to match that script;
# not run with Docker on the development machine, which has no container engine.
x-replica: &replica
  build:
    context: ..
    dockerfile: docker/Dockerfile
  environment:
    REACHMAP_DB: postgres://reachmap:${REACHMAP_DB_PASSWORD:-reachmap}@postgres:5432/reachmap
    REACHMAP_DB_POLL_MS: "2000"
    # Bearer key for site and wind-case writes; unset = writes refused (403).
    REACHMAP_API_KEY: ${REACHMAP_API_KEY:-}
    REACHMAP_CORS_ORIGINS: ${REACHMAP_CORS_ORIGINS:-}
    # nginx's X-Forwarded-Proto/Host are believed from the compose network only.
    REACHMAP_TRUSTED_PROXIES: ${REACHMAP_TRUSTED_PROXIES:-}
    RUST_LOG: info
  depends_on:
    postgres:
      condition: service_healthy
  stop_grace_period: 30s
  restart: unless-stopped

services:
  postgres:
    image: postgres:15-bookworm
    environment:
      POSTGRES_USER: reachmap
      POSTGRES_PASSWORD: ${REACHMAP_DB_PASSWORD:-reachmap}
      POSTGRES_DB: reachmap
    volumes:
      - reachmap-pg:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "reachmap", "-d", "reachmap"]
      interval: 2s
      timeout: 2s
      retries: 30
    restart: unless-stopped

  replica-a:
    <<: *replica
    environment:
      REACHMAP_DB: postgres://reachmap:${REACHMAP_DB_PASSWORD:-reachmap}@postgres:5432/reachmap
      REACHMAP_DB_POLL_MS: "2000"
      REACHMAP_API_KEY: ${REACHMAP_API_KEY:-}
      REACHMAP_CORS_ORIGINS: ${REACHMAP_CORS_ORIGINS:-}
      REACHMAP_TRUSTED_PROXIES: ${REACHMAP_TRUSTED_PROXIES:-}
      # This one imports the shipped catalogue into the shared database (docker/entrypoint.sh).
      REACHMAP_SEED_CATALOGUE: "1"
      RUST_LOG: info
  replica-b: *replica

  nginx:
    image: nginx:1.22-bookworm
    ports:
      - "8080:8080"
    volumes:
      - ./nginx.conf:/etc/nginx/nginx.conf:ro
    depends_on:
      - replica-a
      - replica-b
    restart: unless-stopped

volumes:
  reachmap-pg:
