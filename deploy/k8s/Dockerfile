# The image deploy/k8s/campaign-job.yaml runs: the binary and the specs.
FROM rust:1-bookworm AS build
WORKDIR /src
COPY . .
RUN cargo build --release --locked --bin swarmcheck

FROM debian:bookworm-slim
COPY --from=build /src/target/release/swarmcheck /usr/local/bin/swarmcheck
COPY specs /swarmcheck/specs
WORKDIR /swarmcheck
