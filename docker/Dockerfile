# camnav container images, built from the repository root:
#   docker build -f docker/Dockerfile -t camnav .                  camnavd (the default target)
#   docker compose -f docker/compose.yaml up                       the demo (see compose.yaml)
# Every stage takes its packages from Debian's archive through scripts/install-deps, and the
# build stage builds with scripts/build: the same scripts CI runs.

# ---- build: compiles camnav (no tests) ----------------------------------------------------------
FROM debian:12-slim AS build
COPY scripts/install-deps /src/scripts/install-deps
RUN /src/scripts/install-deps --build
COPY . /src
RUN CAMNAV_BUILD_DIR=/build CAMNAV_TESTS=0 /src/scripts/build

# ---- camnavd: the runtime image (only runtime libraries, a non-root user) -----------------------
FROM debian:12-slim AS camnavd
COPY scripts/install-deps /tmp/install-deps
RUN /tmp/install-deps --runtime && rm -rf /var/lib/apt/lists/* /tmp/install-deps \
 && mkdir -p /config /data && chown 10001:10001 /data
COPY --from=build /build/bin/camnavd /build/bin/camnav /usr/local/bin/
COPY --from=build /src/web /usr/share/camnav/web
COPY --from=build /src/floorplans /usr/share/camnav/floorplans
COPY --from=build /src/config/vocabulary /usr/share/camnav/vocabulary
USER 10001:10001
VOLUME ["/config", "/data"]
EXPOSE 8080
HEALTHCHECK --interval=15s --timeout=5s --start-period=20s \
  CMD ["camnavd", "--healthcheck", "--listen", "127.0.0.1:8080"]
ENTRYPOINT ["tini", "--", "camnavd"]
CMD ["--building", "/config/building.json", "--data", "/data", "--listen", "0.0.0.0:8080", \
     "--web-root", "/usr/share/camnav/web", \
     "--vocabulary", "/usr/share/camnav/vocabulary/brisk-k10-l4.voc"]

# ---- demo-render: the demo building's camera footage and walks, rendered once ------------------
FROM build AS demo-render
RUN /build/bin/camnav sim --scenario /src/floorplans/demo/demo.scenario.json --out /demo

# ---- demo-cameras: the demo's three cameras over RTSP (GStreamer's RTSP server) ---------------
FROM debian:12-slim AS demo-cameras
COPY scripts/install-deps /tmp/install-deps
RUN /tmp/install-deps --rtsp && rm -rf /var/lib/apt/lists/* /tmp/install-deps
COPY scripts/rtsp-serve /usr/local/bin/rtsp-serve
COPY --from=demo-render /demo/cameras /usr/share/camnav/demo/cameras
USER 10001:10001
EXPOSE 8554
ENTRYPOINT ["tini", "--", "rtsp-serve"]
CMD ["--host", "0.0.0.0", "--port", "8554", "--fps", "2", \
     "cam-lobby=/usr/share/camnav/demo/cameras/cam-lobby/%05d.png", \
     "cam-corridor-west=/usr/share/camnav/demo/cameras/cam-corridor-west/%05d.png", \
     "cam-corridor-east=/usr/share/camnav/demo/cameras/cam-corridor-east/%05d.png"]

# ---- demo: camnavd with the rendered walks for the web client's "Try the demo walk" -----------
FROM camnavd AS demo
COPY --from=demo-render /demo /usr/share/camnav/demo
CMD ["--building", "/usr/share/camnav/floorplans/demo/building.json", "--data", "/data", \
     "--listen", "0.0.0.0:8080", "--web-root", "/usr/share/camnav/web", \
     "--vocabulary", "/usr/share/camnav/vocabulary/brisk-k10-l4.voc", \
     "--demo-walks", "/usr/share/camnav/demo"]

# ---- the default target: camnavd ----------------------------------------------------------------
FROM camnavd
