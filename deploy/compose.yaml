# Two basplan replicas on one PostgreSQL behind nginx: any replica answers any plan, its
# stream (with Last-Event-ID resume) and the list. Written and reviewed, not run (no
# container engine on the development machines).
#
#   BASPLAN_TOKEN=… POSTGRES_PASSWORD=… docker compose -f deploy/compose.yaml up --build
#
# Then plan through the proxy on http://127.0.0.1:8080 as in the README.
name: basplan

services:
  postgres:
    image: postgres:16-bookworm
    environment:
      POSTGRES_USER: basplan
      POSTGRES_DB: basplan
      POSTGRES_PASSWORD: ${POSTGRES_PASSWORD:?set POSTGRES_PASSWORD}
    volumes:
      - postgres-data:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U basplan -d basplan"]
      interval: 5s
      timeout: 3s
      retries: 10

  # One service, two replicas: the proxy reaches them by the service name.
  basplan:
    build: ..
    deploy:
      replicas: 2
    environment:
      BASPLAN_STORE: postgres://basplan:${POSTGRES_PASSWORD}@postgres:5432/basplan
      BASPLAN_TOKEN: ${BASPLAN_TOKEN:?set BASPLAN_TOKEN}
      BASPLAN_BIND: 0.0.0.0:8080
      BASPLAN_LOG_FORMAT: json
    depends_on:
      postgres:
        condition: service_healthy
    # The image's HEALTHCHECK probes /healthz; stop within the server's 10 s grace.
    stop_grace_period: 15s

  proxy:
    image: nginx:1.27-bookworm
    ports:
      - "127.0.0.1:8080:8080"
    volumes:
      - ./nginx.conf:/etc/nginx/conf.d/default.conf:ro
    depends_on:
      - basplan

volumes:
  postgres-data:
