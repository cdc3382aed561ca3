//! The campaign directory: writing and refusing it, `campaign.json`, run file names, and
//! reading the run records back.

use std::path::{Path, PathBuf};

use super::{record_path, run_seed, Campaign, MonteCarloError, RunRecord, Shard};

/// [`MonteCarloError::Io`]: `what` (`write`, `remove`, …) failed on `path`.
pub(super) fn io_err(what: &'static str, path: &Path, source: std::io::Error) -> MonteCarloError {
    MonteCarloError::Io {
        what,
        path: path.to_path_buf(),
        source,
    }
}

pub(super) fn write_file(path: &Path, text: &str) -> Result<(), MonteCarloError> {
    std::fs::write(path, text).map_err(|e| io_err("write", path, e))
}

/// Read `campaign.json` of `dir`.
pub fn read_campaign(dir: &Path) -> Result<Campaign, MonteCarloError> {
    let path = dir.join("campaign.json");
    let text = match std::fs::read_to_string(&path) {
        Ok(text) => text,
        Err(source) => return Err(MonteCarloError::ReadCampaign { path, source }),
    };
    serde_json::from_str(&text).map_err(|source| MonteCarloError::ParseCampaign { path, source })
}

fn campaign_json(c: &Campaign) -> String {
    serde_json::to_string_pretty(c).unwrap_or_default() + "\n"
}

/// Prepare `dir` for `campaign`: create it and `runs/`, refuse (without `force`) a
/// directory that is not this campaign's ([`refuse_foreign_dir`]), and remove the run
/// files of a previous one. Nothing is written when it refuses.
pub(super) fn prepare_dir(dir: &Path, campaign: &Campaign, force: bool) -> Result<(), MonteCarloError> {
    if !force {
        refuse_foreign_dir(dir, campaign)?;
    }
    let runs = dir.join("runs");
    std::fs::create_dir_all(&runs).map_err(|e| io_err("create the directory", &runs, e))?;
    let entries = std::fs::read_dir(&runs).map_err(|e| io_err("read the directory", &runs, e))?;
    for entry in entries.flatten() {
        let name = entry.file_name();
        if run_file_index(&name.to_string_lossy()).is_some() {
            let p = entry.path();
            std::fs::remove_file(&p).map_err(|e| io_err("remove the old run file", &p, e))?;
        }
    }
    for f in ["aggregate.json", "curves.csv"] {
        let p = dir.join(f);
        if p.exists() {
            std::fs::remove_file(&p).map_err(|e| io_err("remove the old", &p, e))?;
        }
    }
    write_file(&dir.join("campaign.json"), &campaign_json(campaign))?;
    write_file(&dir.join("scenario.toml"), &campaign.scenario_source)
}

/// Without `--force`, a campaign is written only into a directory that does not exist,
/// is empty, or holds this campaign already (its `campaign.json` matches). A directory
/// without `campaign.json` may hold only what a campaign leaves before writing it (a
/// `runs/` of run files) and the default shard directories `shard-I-of-N` (so that
/// `mc-merge` writes `out/mc/NAME` beside its shards): anything else is someone else's,
/// and is refused, as is a file, an unreadable `campaign.json` or another campaign's.
fn refuse_foreign_dir(dir: &Path, campaign: &Campaign) -> Result<(), MonteCarloError> {
    let meta = match std::fs::metadata(dir) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(io_err("examine the output directory", dir, e)),
    };
    if !meta.is_dir() {
        return Err(MonteCarloError::OutIsAFile { dir: dir.to_path_buf() });
    }
    if dir.join("campaign.json").exists() {
        let old = read_campaign(dir).map_err(|e| MonteCarloError::UnreadableCampaign {
            dir: dir.to_path_buf(),
            source: Box::new(e),
        })?;
        let mut diff = old.differences(campaign);
        if old.shard != campaign.shard {
            diff.push(format!("shard {} vs {}", old.shard, campaign.shard));
        }
        if !diff.is_empty() {
            return Err(MonteCarloError::OtherCampaign {
                dir: dir.to_path_buf(),
                differences: diff,
            });
        }
        return Ok(());
    }
    let entries = std::fs::read_dir(dir).map_err(|e| io_err("read the directory", dir, e))?;
    let mut foreign: Vec<String> = entries
        .flatten()
        .filter(|e| !is_campaign_leftover(&e.path()))
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    if foreign.is_empty() {
        return Ok(());
    }
    foreign.sort();
    Err(MonteCarloError::ForeignDir {
        dir: dir.to_path_buf(),
        entries: foreign,
    })
}

/// An entry of a directory without `campaign.json` that a campaign may write beside:
/// `runs/` holding only run files, or a default shard directory `shard-I-of-N`.
fn is_campaign_leftover(path: &Path) -> bool {
    let Some(name) = path.file_name().and_then(|n| n.to_str()) else {
        return false;
    };
    if !path.is_dir() {
        return false;
    }
    if name == "runs" {
        return std::fs::read_dir(path).is_ok_and(|entries| {
            entries
                .flatten()
                .all(|e| run_file_index(&e.file_name().to_string_lossy()).is_some())
        });
    }
    let shard = name
        .strip_prefix("shard-")
        .and_then(|rest| rest.split_once("-of-"))
        .and_then(|(i, n)| format!("{i}/{n}").parse::<Shard>().ok());
    shard.is_some_and(|s| name == format!("shard-{}-of-{}", s.index, s.count))
}

/// A path as a shell word: as it is when it is plain, else in single quotes.
fn shell_word(p: &Path) -> String {
    let s = p.display().to_string();
    let plain = !s.is_empty()
        && s.bytes()
            .all(|b| b.is_ascii_alphanumeric() || b"/._-+=:,@%".contains(&b));
    if plain {
        s
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

/// How to repair run `index` of `campaign` whose record in `dir` is damaged or another
/// run's: re-fly it alone beside `dir` (the record and series come out byte for byte the
/// same) and copy its files back, or delete the record and re-run.
fn refly_help(dir: &Path, campaign: &Campaign, index: u64) -> String {
    let record = record_path(dir, index);
    let rerun = format!(
        "or delete {} and re-run the campaign (or its shard, or the merge) with the same arguments",
        record.display()
    );
    let scenario = dir.join("scenario.toml");
    let beside = match dir.file_name() {
        Some(name) => dir.with_file_name(format!("{}-run_{index:05}", name.to_string_lossy())),
        None => PathBuf::from(format!("run_{index:05}")),
    };
    let scenario_arg = if scenario.is_file() {
        shell_word(&scenario)
    } else {
        "SCENARIO".to_owned()
    };
    format!(
        "re-fly run {index} alone and copy its files back: `sil monte-carlo --scenario {scenario_arg} --seed {} --first-run {index} --runs 1 --out {out} && cp {out}/runs/run_{index:05}.* {runs}/`, {rerun}",
        campaign.base_seed,
        out = shell_word(&beside),
        runs = shell_word(&dir.join("runs")),
    )
}

/// `run_KKKKK.json`, `run_KKKKK.series.csv` or `run_KKKKK.mcap` → (index, is the record).
pub(super) fn run_file_index(name: &str) -> Option<(u64, bool)> {
    let rest = name.strip_prefix("run_")?;
    let (digits, record) = if let Some(d) = rest.strip_suffix(".series.csv") {
        (d, false)
    } else if let Some(d) = rest.strip_suffix(".mcap") {
        (d, false)
    } else {
        (rest.strip_suffix(".json")?, true)
    };
    if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    Some((digits.parse().ok()?, record))
}

/// Read the run records of `campaign` (its shard: all runs of a whole or merged campaign)
/// from `dir/runs`, in index order.
pub fn read_records(dir: &Path, campaign: &Campaign) -> Result<Vec<RunRecord>, MonteCarloError> {
    let mut out = Vec::with_capacity(campaign.runs as usize);
    for i in campaign.shard_indices() {
        let path = record_path(dir, i);
        let text = match std::fs::read_to_string(&path) {
            Ok(text) => text,
            Err(source) => return Err(MonteCarloError::ReadRecord { path, source }),
        };
        out.push(parse_record(dir, campaign, i, &text)?);
    }
    Ok(out)
}

/// The record of run `i` of `campaign` from the text of `dir`'s `runs/run_KKKKK.json`:
/// it must read and be run `i` with its derived seed; the error says how to re-fly it.
pub(super) fn parse_record(dir: &Path, campaign: &Campaign, i: u64, text: &str) -> Result<RunRecord, MonteCarloError> {
    let path = record_path(dir, i);
    let r: RunRecord = match serde_json::from_str(text) {
        Ok(r) => r,
        Err(source) => {
            return Err(MonteCarloError::ParseRecord {
                path,
                source,
                refly: refly_help(dir, campaign, i),
            })
        }
    };
    let seed = run_seed(campaign.base_seed, i);
    if r.index != i || r.seed != seed {
        return Err(MonteCarloError::WrongRecord {
            path,
            found_index: r.index,
            found_seed: r.seed,
            index: i,
            seed,
            refly: refly_help(dir, campaign, i),
        });
    }
    Ok(r)
}
