# basplan: multi-stage build. Written carefully but not built here (no Docker engine on
# the development machines); see README, "Container".
#
#   docker build -t basplan .
#   docker run --rm -p 8080:8080 -v basplan-data:/var/lib/basplan basplan
#
# Plans are kept in SQLite under /var/lib/basplan (a volume, so that they survive the
# container); set BASPLAN_STORE=postgres://… to share them between replicas (deploy/).

FROM rust:1.89-bookworm AS build
WORKDIR /src
# rusqlite compiles its bundled SQLite with the image's C compiler.
# Everything the manifest names (the bench targets too) and the files the binary embeds
# (robots/, assets/: Swagger UI, the dashboard and uPlot; examples/: the dashboard's
# presets).
COPY Cargo.toml Cargo.lock ./
COPY src ./src
COPY robots ./robots
COPY assets ./assets
COPY benches ./benches
COPY examples ./examples
RUN cargo build --release --locked --bin basplan

FROM debian:bookworm-slim
# curl only for the health check.
RUN apt-get update \
    && apt-get install -y --no-install-recommends curl ca-certificates \
    && rm -rf /var/lib/apt/lists/* \
    && useradd --system --uid 10001 --no-create-home basplan \
    && mkdir -p /var/lib/basplan && chown basplan /var/lib/basplan
COPY --from=build /src/target/release/basplan /usr/local/bin/basplan
USER basplan
# Listen on every interface inside the container; publish the port to choose who reaches it.
# Your own robot files: mount a folder and name it, e.g.
#   docker run -v "$PWD/my_robots:/robots:ro" -e BASPLAN_ROBOTS_DIR=/robots -p 8080:8080 basplan
ENV BASPLAN_BIND=0.0.0.0:8080 \
    BASPLAN_LOG_FORMAT=json \
    BASPLAN_STORE=sqlite:///var/lib/basplan/plans.sqlite3
VOLUME /var/lib/basplan
EXPOSE 8080
HEALTHCHECK --interval=10s --timeout=3s --start-period=5s --retries=3 \
    CMD curl -fsS http://127.0.0.1:8080/healthz || exit 1
STOPSIGNAL SIGTERM
ENTRYPOINT ["/usr/local/bin/basplan"]
CMD ["serve"]
