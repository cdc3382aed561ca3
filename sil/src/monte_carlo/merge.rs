//! `mc-merge`: the shard directories of one campaign merged into one.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::aggregate::write_aggregate;
use super::curves::read_series;
use super::directory::{io_err, parse_record, prepare_dir, run_file_index};
use super::runner::CampaignReport;
use super::{read_campaign, record_path, series_path, Campaign, MonteCarloError, Shard};

/// Check that merging into `out` writes or removes none of the shards' files: `out` and
/// `out/runs` are none of the shard directories (or their `runs/`), and no file that
/// [`prepare_dir`] removes or the merge writes is a shard's file, by path (`..` and
/// symbolic links resolved) or by device and inode (hard links).
fn check_merge_outputs(dirs: &[PathBuf], out: &Path, indices: std::ops::Range<u64>) -> Result<(), MonteCarloError> {
    let mut inputs = crate::outputs::Inputs::new();
    for d in dirs {
        inputs.add_dir("the shard's", d);
        inputs.add_dir("the shard's", &d.join("runs"));
    }
    let runs = out.join("runs");
    let mut written = vec![out.to_path_buf(), runs.clone()];
    for f in ["campaign.json", "scenario.toml", "aggregate.json", "curves.csv"] {
        written.push(out.join(f));
    }
    // The run files prepare_dir removes.
    if let Ok(entries) = std::fs::read_dir(&runs) {
        for e in entries.flatten() {
            if run_file_index(&e.file_name().to_string_lossy()).is_some() {
                written.push(e.path());
            }
        }
    }
    for i in indices {
        written.push(record_path(out, i));
        written.push(series_path(out, i));
    }
    for path in &written {
        inputs
            .check("--out", path)
            .map_err(|source| MonteCarloError::MergeOverwrites {
                out: out.to_path_buf(),
                path: path.clone(),
                reason: source.reason(),
                source: Box::new(source),
            })?;
    }
    Ok(())
}

/// Merge shard directories into `out`: check that they are the shards of one campaign,
/// each present once, each with exactly its runs; copy the run files into `out/runs`;
/// write `campaign.json` (shard 0/1) and the aggregate as one machine would.
pub fn merge(dirs: &[PathBuf], out: &Path, force: bool) -> Result<CampaignReport, MonteCarloError> {
    let Some(first_dir) = dirs.first() else {
        return Err(MonteCarloError::NoShards);
    };
    let campaigns: Vec<Campaign> = dirs.iter().map(|d| read_campaign(d)).collect::<Result<_, _>>()?;
    let first = &campaigns[0];
    for (d, c) in dirs.iter().zip(&campaigns).skip(1) {
        let diff = first.differences(c);
        if !diff.is_empty() {
            return Err(MonteCarloError::NotSameCampaign {
                first: first_dir.clone(),
                other: d.clone(),
                differences: diff,
            });
        }
    }
    check_merge_outputs(dirs, out, first.indices())?;
    let mut by_shard: BTreeMap<u64, &PathBuf> = BTreeMap::new();
    for (d, c) in dirs.iter().zip(&campaigns) {
        if let Some(other) = by_shard.insert(c.shard.index, d) {
            return Err(MonteCarloError::ShardTwice {
                shard: c.shard,
                first: other.clone(),
                second: d.clone(),
            });
        }
    }
    let missing: Vec<u64> = (0..first.shard.count).filter(|i| !by_shard.contains_key(i)).collect();
    if !missing.is_empty() {
        return Err(MonteCarloError::MissingShards {
            missing,
            count: first.shard.count,
        });
    }
    // Every shard holds exactly its runs (records and series of the runs that flew).
    for (d, c) in dirs.iter().zip(&campaigns) {
        let runs_dir = d.join("runs");
        let entries = match std::fs::read_dir(&runs_dir) {
            Ok(entries) => entries,
            Err(source) => return Err(MonteCarloError::ReadShardRuns { dir: runs_dir, source }),
        };
        let mut names: Vec<String> = entries
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        for name in &names {
            if let Some((i, _)) = run_file_index(name) {
                if !c.indices().contains(&i) || !c.shard.holds(i) {
                    return Err(MonteCarloError::RunNotOfShard {
                        path: runs_dir.join(name),
                        index: i,
                        shard: c.shard,
                        campaign_runs: c.indices(),
                    });
                }
            }
        }
        let absent: Vec<u64> = c
            .shard_indices()
            .into_iter()
            .filter(|&i| !record_path(d, i).exists())
            .collect();
        if !absent.is_empty() {
            return Err(MonteCarloError::ShardIncomplete {
                dir: d.clone(),
                shard: c.shard,
                absent,
            });
        }
    }
    let merged = Campaign {
        shard: Shard::ALL,
        ..first.clone()
    };
    // Read and check every source file before the output directory is touched, so a
    // damaged shard is named as it is and leaves no half-merged directory behind.
    let mut runs = Vec::new();
    for i in merged.indices() {
        let d = by_shard[&(i % first.shard.count)];
        let src = record_path(d, i);
        let text = std::fs::read_to_string(&src).map_err(|e| io_err("read", &src, e))?;
        let r = parse_record(d, first, i, &text)?;
        let series = series_path(d, i);
        if series.exists() {
            read_series(&series)?;
        }
        runs.push((i, r.seed, r.error));
    }
    prepare_dir(out, &merged, force)?;
    for i in merged.indices() {
        let d = by_shard[&(i % first.shard.count)];
        let dst = record_path(out, i);
        std::fs::copy(record_path(d, i), &dst).map_err(|e| io_err("copy the run record to", &dst, e))?;
        let series = series_path(d, i);
        if series.exists() {
            let dst = series_path(out, i);
            std::fs::copy(&series, &dst).map_err(|e| io_err("copy the series to", &dst, e))?;
        }
    }
    write_aggregate(out, &merged)?;
    Ok(CampaignReport {
        runs,
        out: out.to_path_buf(),
    })
}
