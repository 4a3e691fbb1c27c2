//! The campaign journal: an append-only JSON Lines file of finished runs, so that a campaign
//! killed half-way can resume and still end with the report an uninterrupted campaign
//! would have written, byte for byte.
//!
//! Line 1 is a header naming the campaign's settings (controller, schedule, faults, check
//! mode, scenarios with a digest of each one's content, seeds, shard); every further line
//! is one finished run, the whole [`RunResult`] through serde. Lines are written as runs
//! finish (any order) and synced to disk in batches; a line cut short by a kill is dropped
//! on resume. Resuming against a journal whose header differs is refused, and so is one
//! whose runs this build does not make again (`explore::same_build`).

use super::{Campaign, RunResult};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use xxhash_rust::xxh3::xxh3_64;

/// The `format` field of a journal header.
pub const JOURNAL_FORMAT: &str = "swarmcheck-journal";
/// Finished runs keyed by (scenario index, seed).
pub type Finished = BTreeMap<(usize, u64), RunResult>;
/// Finished runs between syncs to disk, and the longest time between them.
pub const SYNC_EVERY: usize = 64;
/// How long finished runs may wait in the journal before they are synced to disk.
pub const SYNC_AFTER: Duration = Duration::from_secs(1);

/// The journal's first line: everything that decides a campaign's results.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Header {
    /// [`JOURNAL_FORMAT`].
    pub format: String,
    /// The journal format's version.
    pub version: u32,
    /// The controller spec.
    pub controller: String,
    /// The schedule's name.
    pub schedule: String,
    /// The fault settings, as [`Campaign::faults_label`] writes them.
    pub faults: String,
    /// How drops are judged.
    pub check: crate::oracle::CheckMode,
    /// The scenario files with a digest of each, so a changed file is noticed.
    pub scenarios: Vec<String>,
    /// xxh3-64 (hex) of each scenario's bincode encoding, after command-line overrides.
    pub digests: Vec<String>,
    /// The seed range, half-open.
    pub seeds: [u64; 2],
    /// The shard, as [`Campaign::shard_label`] writes it.
    pub shard: String,
}

impl Header {
    /// The header of a campaign: everything that decides which runs it has and what they do.
    pub fn new(controller: &str, c: &Campaign) -> Header {
        Header {
            format: JOURNAL_FORMAT.into(),
            version: 1,
            controller: controller.into(),
            schedule: c.schedule.clone(),
            faults: c.faults_label(),
            check: c.check,
            scenarios: c.scenarios.iter().map(|(n, _)| n.clone()).collect(),
            digests: c
                .scenarios
                .iter()
                .map(|(_, s)| {
                    let b = bincode::serde::encode_to_vec(s, bincode::config::standard())
                        .expect("scenarios encode");
                    format!("{:016x}", xxh3_64(&b))
                })
                .collect(),
            seeds: [c.seeds.start, c.seeds.end],
            shard: c.shard_label(),
        }
    }

    fn line(&self) -> String {
        serde_json::to_string(self).expect("headers serialize")
    }

    /// The default journal's name: `campaign-<xxh3 of the header>.journal`, so the same
    /// command over the same corpus finds its own journal again.
    pub fn file_name(&self) -> String {
        format!("campaign-{:016x}.journal", xxh3_64(self.line().as_bytes()))
    }
}

/// An open journal, appending.
pub struct Journal {
    file: File,
    /// Where the journal is.
    pub path: PathBuf,
    unsynced: usize,
    last_sync: Instant,
}

impl Journal {
    /// Opens `path`: reads the runs it holds (which must belong to the campaign of
    /// `header`), drops a trailing line cut short, and appends from there; or, when the file
    /// does not exist and `must_exist` is false, creates it with the header. Returns the
    /// journal and the finished runs keyed by (scenario index, seed).
    pub fn open(
        path: &Path,
        header: &Header,
        must_exist: bool,
    ) -> Result<(Journal, Finished), String> {
        let shown = path.display();
        let mut done = BTreeMap::new();
        let exists = path.exists();
        if !exists && must_exist {
            return Err(format!("{shown}: cannot resume: no such journal"));
        }
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(path)
            .map_err(|e| format!("{shown}: cannot open the journal: {e}"))?;
        let mut text = Vec::new();
        file.read_to_end(&mut text)
            .map_err(|e| format!("{shown}: cannot read the journal: {e}"))?;
        // Only whole lines count: a kill can cut the last one short.
        let whole = text.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
        if whole == 0 {
            file.set_len(0)
                .and_then(|_| file.seek(SeekFrom::Start(0)))
                .and_then(|_| writeln!(file, "{}", header.line()))
                .and_then(|_| file.sync_all())
                .map_err(|e| format!("{shown}: cannot write the journal: {e}"))?;
        } else {
            let body = std::str::from_utf8(&text[..whole])
                .map_err(|_| format!("{shown}: not a swarmcheck journal (not UTF-8)"))?;
            let mut lines = body.lines();
            let first: Header = lines
                .next()
                .and_then(|l| serde_json::from_str(l).ok())
                .filter(|h: &Header| h.format == JOURNAL_FORMAT)
                .ok_or_else(|| format!("{shown}:1: not a swarmcheck journal"))?;
            if first.version != 1 {
                return Err(format!(
                    "{shown}:1: journal version {} is not supported (this swarmcheck reads 1)",
                    first.version
                ));
            }
            if &first != header {
                return Err(format!(
                    "{shown}:1: the journal is of a different campaign (settings, scenario files or seeds differ); it cannot be resumed with these"
                ));
            }
            let index: BTreeMap<&String, usize> = header
                .scenarios
                .iter()
                .enumerate()
                .map(|(i, s)| (s, i))
                .collect();
            for (n, l) in lines.enumerate() {
                let at = n + 2;
                let r: RunResult = serde_json::from_str(l)
                    .map_err(|e| format!("{shown}:{at}: not a finished run: {e}"))?;
                let i = *index
                    .get(&r.scenario)
                    .ok_or_else(|| format!("{shown}:{at}: a run of unknown scenario"))?;
                done.insert((i, r.seed), r);
            }
            file.set_len(whole as u64)
                .and_then(|_| file.seek(SeekFrom::End(0)).map(|_| ()))
                .map_err(|e| format!("{shown}: cannot write the journal: {e}"))?;
        }
        Ok((
            Journal {
                file,
                path: path.to_path_buf(),
                unsynced: 0,
                last_sync: Instant::now(),
            },
            done,
        ))
    }

    /// Appends one finished run (one `write` call, so a kill leaves whole lines or one
    /// line cut short); syncs every [`SYNC_EVERY`] runs or [`SYNC_AFTER`].
    pub fn append(&mut self, r: &RunResult) -> std::io::Result<()> {
        let mut line = serde_json::to_string(r).expect("runs serialize");
        line.push('\n');
        self.file.write_all(line.as_bytes())?;
        self.unsynced += 1;
        if self.unsynced >= SYNC_EVERY || self.last_sync.elapsed() >= SYNC_AFTER {
            self.sync()?;
        }
        Ok(())
    }

    /// Syncs what was written to disk.
    pub fn sync(&mut self) -> std::io::Result<()> {
        self.file.sync_data()?;
        self.unsynced = 0;
        self.last_sync = Instant::now();
        Ok(())
    }
}
