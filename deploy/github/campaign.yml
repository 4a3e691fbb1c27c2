# A sharded swarmcheck campaign on a GitHub Actions matrix: copy into .github/workflows/.
# Each matrix job runs one shard (`--shard auto` reads SWARMCHECK_SHARD_INDEX/COUNT), uploads
# its report and failing traces; the merge job joins the reports into the whole campaign's
# report (and JUnit) and fails if any run failed.
name: campaign

on:
  workflow_dispatch:
  schedule:
    - cron: "17 3 * * *"

env:
  SHARDS: 4
  SEEDS: "0..10000"
  SPECS: "specs/pentagram.toml specs/ring.toml specs/corridor.toml"

jobs:
  shard:
    runs-on: ubuntu-latest
    strategy:
      fail-fast: false
      matrix:
        shard: [1, 2, 3, 4] # keep in step with SHARDS
    env:
      SWARMCHECK_SHARD_INDEX: ${{ matrix.shard }}
      SWARMCHECK_SHARD_COUNT: 4
    steps:
      - uses: actions/checkout@v4
      - uses: dtolnay/rust-toolchain@stable
      - uses: Swatinem/rust-cache@v2
      - run: cargo build --release
      # Exit 1 (a run failed) is a finding, not a broken job: the merge job decides.
      - run: |
          mkdir -p out
          target/release/swarmcheck check $SPECS --seeds "$SEEDS" --shard auto \
            --corpus out/corpus --json-report out/report-${{ matrix.shard }}.json || [ $? -eq 1 ]
      - uses: actions/upload-artifact@v4
        with:
          name: shard-${{ matrix.shard }}
          path: out/

  merge:
    needs: shard
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4
      - uses: dtolnay/rust-toolchain@stable
      - uses: Swatinem/rust-cache@v2
      - run: cargo build --release
      - uses: actions/download-artifact@v4
        with:
          path: shards
      - run: target/release/swarmcheck merge shards/*/report-*.json -o merged.json --junit junit.xml
      - if: always()
        uses: actions/upload-artifact@v4
        with:
          name: campaign
          path: |
            merged.json
            junit.xml
            shards/*/corpus/
