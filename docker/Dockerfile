# Build from the repository root:  docker build -f docker/Dockerfile -t fem_ribbon .
# The image runs the same install script as CI (docker/install.sh), so CI tests what it holds.
FROM debian:bookworm
ENV DEBIAN_FRONTEND=noninteractive \
    OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 \
    FEM_RIBBON_VENV=/opt/fem_ribbon/venv
COPY . /src
WORKDIR /src
RUN bash docker/install.sh && rm -rf /root/.cache/pip
ENV PATH=/opt/fem_ribbon/venv/bin:$PATH
# Warm the JIT cache so the first run in a container is not dominated by gcc.
RUN fem-ribbon demo --out /tmp/warm && rm -rf /tmp/warm
CMD ["fem-ribbon", "demo", "--out", "/out"]
