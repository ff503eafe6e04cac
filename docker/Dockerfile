# camnavd container image. Build from the repository root:
#   docker build -f docker/Dockerfile -t camnav .
# Both stages take their packages from Debian's archive through scripts/install-deps, the same
# script CI runs.

FROM debian:12-slim AS build
COPY scripts/install-deps /src/scripts/install-deps
RUN /src/scripts/install-deps
COPY . /src
RUN CAMNAV_BUILD_DIR=/build CAMNAV_TESTS=0 /src/scripts/build

FROM debian:12-slim
COPY scripts/install-deps /tmp/install-deps
RUN /tmp/install-deps --runtime && rm -rf /var/lib/apt/lists/* /tmp/install-deps \
 && mkdir -p /config /data && chown 10001:10001 /data
COPY --from=build /build/bin/camnavd /build/bin/camnav /usr/local/bin/
COPY --from=build /src/web /usr/share/camnav/web
COPY --from=build /src/floorplans /usr/share/camnav/floorplans
USER 10001:10001
VOLUME ["/config", "/data"]
EXPOSE 8080
HEALTHCHECK --interval=15s --timeout=5s --start-period=20s \
  CMD ["camnavd", "--healthcheck", "--listen", "127.0.0.1:8080"]
ENTRYPOINT ["tini", "--", "camnavd"]
CMD ["--building", "/config/building.json", "--listen", "0.0.0.0:8080", \
     "--web-root", "/usr/share/camnav/web"]
