# ClusterFuzzLite's build image for the cargo-fuzz targets in fuzz/ (deploy/README.md).
FROM gcr.io/oss-fuzz-base/base-builder-rust
COPY . $SRC/swarmcheck
WORKDIR $SRC/swarmcheck
COPY .clusterfuzzlite/build.sh $SRC/
