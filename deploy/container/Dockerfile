# vkwave in a container: Debian 12 with lavapipe (Mesa 25.0.7 from
# bookworm-backports, the driver vkwave is tuned for), so it renders on any
# node with no GPU; on an NVIDIA node the NVIDIA Container Toolkit adds the
# driver's Vulkan ICD (NVIDIA_DRIVER_CAPABILITIES below asks for it) and
# vkwave picks the GPU over lavapipe by itself (`vkwave info` lists both).
#
#   docker build -f deploy/container/Dockerfile -t vkwave .
#   docker run --rm -v "$PWD/out:/out" vkwave render cornell -o /out/cornell.png
#   docker run --rm --gpus all -v "$PWD/out:/out" vkwave render cornell -o /out/cornell.png

FROM rust:1-bookworm AS build
RUN apt-get update -q \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends \
      libshaderc-dev glslang-dev spirv-tools g++ \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY . .
RUN cargo build --release --locked && strip target/release/vkwave

FROM debian:bookworm-slim
RUN printf 'Types: deb\nURIs: http://deb.debian.org/debian\nSuites: bookworm-backports\nComponents: main\nSigned-By: /usr/share/keyrings/debian-archive-keyring.gpg\n' \
      > /etc/apt/sources.list.d/bookworm-backports.sources \
 && apt-get update -q \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends libvulkan1 \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends \
      -t bookworm-backports mesa-vulkan-drivers \
 && rm -rf /var/lib/apt/lists/*
COPY --from=build /src/target/release/vkwave /usr/local/bin/vkwave
# The NVIDIA Container Toolkit mounts the Vulkan ICD only with "graphics".
ENV NVIDIA_VISIBLE_DEVICES=all \
    NVIDIA_DRIVER_CAPABILITIES=compute,graphics,utility
WORKDIR /out
ENTRYPOINT ["vkwave"]
CMD ["info"]
