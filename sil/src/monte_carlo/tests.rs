use super::directory::run_file_index;
use super::runner::worker_pool;
use super::*;

#[cfg(target_os = "linux")]
#[test]
fn campaign_workers_run_at_the_requested_nice_and_the_caller_keeps_its_own() {
    use crate::sched::proc_view::own_nice;
    let base = own_nice();
    for nice in [0, 4, DEFAULT_WORKER_NICE] {
        let pool = worker_pool(2, nice).unwrap();
        let workers: Vec<i32> = pool.broadcast(|_| own_nice());
        assert_eq!(workers, vec![(base + i32::from(nice)).min(19); 2], "nice {nice}");
    }
    assert_eq!(own_nice(), base);
}

#[test]
fn run_seed_is_splitmix64() {
    // SplitMix64 seeded with 0: first outputs 0xE220A8397B1DCDAF, 0x6E789E6AA1B965F4.
    assert_eq!(run_seed(0, 0), 0xE220_A839_7B1D_CDAF);
    // Index 1 of base 0 is the state φ, i.e. SplitMix64's second output from 0.
    assert_eq!(run_seed(0, 1), 0x6E78_9E6A_A1B9_65F4);
    assert_ne!(run_seed(1, 0), run_seed(0, 1));
}

#[test]
fn shards_parse_and_partition() {
    let s: Shard = "1/3".parse().unwrap();
    assert_eq!(s, Shard { index: 1, count: 3 });
    assert!("3/3".parse::<Shard>().is_err());
    assert!("0/0".parse::<Shard>().is_err());
    assert!("a/2".parse::<Shard>().is_err());
    assert!("1".parse::<Shard>().is_err());
    let held: Vec<u64> = (0..7).filter(|&i| s.holds(i)).collect();
    assert_eq!(held, vec![1, 4]);
}

#[test]
fn stats_skip_missing_and_name_the_extreme_runs() {
    let s = stats(&[
        (3, Some(2.0)),
        (4, None),
        (5, Some(f64::NAN)),
        (6, Some(4.0)),
        (7, Some(0.0)),
    ]);
    assert_eq!(s.count, 3);
    assert_eq!(s.skipped, 2);
    assert_eq!(s.mean, Some(2.0));
    assert_eq!(s.std, Some(2.0));
    assert_eq!(
        (s.min, s.min_run, s.max, s.max_run),
        (Some(0.0), Some(7), Some(4.0), Some(6))
    );
}

#[test]
fn percentiles_interpolate_between_ranks() {
    assert_eq!(percentile(&[], 0.5), None);
    assert_eq!(percentile(&[7.0], 0.9), Some(7.0));
    assert_eq!(percentile(&[1.0, 3.0], 0.5), Some(2.0));
    let d = [10.0, 20.0, 30.0, 40.0, 50.0];
    assert_eq!(percentile(&d, 0.5), Some(30.0));
    // Rank 0.9 · 4 = 3.6: 40 + 0.6 · 10.
    assert!((percentile(&d, 0.9).unwrap() - 46.0).abs() < 1e-12);
    assert_eq!(percentile(&d, 1.0), Some(50.0));
    assert_eq!(percentile(&d, 0.0), Some(10.0));
}

#[test]
fn landing_aggregate_counts_the_runs_with_a_miss() {
    let record = |index: u64, summary: Option<serde_json::Value>| RunRecord {
        index,
        seed: index,
        dispersed: Vec::new(),
        error: summary.is_none().then(|| "failed".to_owned()),
        summary,
    };
    let miss = |d: f64, retargeted: bool| serde_json::json!({"miss_distance_m": d, "retargeted": retargeted, "miss_from_aim_m": d / 100.0});
    // Ten misses 100, 200, … 1000 m plus a 2500 m one, three retargeted; a failed run, a
    // run without touchdown (null miss) and a run of another mode are not counted.
    let mut records: Vec<RunRecord> = (1..=10)
        .map(|k| record(k, Some(miss(100.0 * k as f64, k % 4 == 0))))
        .collect();
    records.push(record(11, Some(miss(2500.0, true))));
    records.push(record(12, None));
    records.push(record(
        13,
        Some(serde_json::json!({"miss_distance_m": null, "retargeted": true})),
    ));
    records.push(record(14, Some(serde_json::json!({"range_m": 3.0}))));
    let a = LandingAggregate::from_records(&records);
    assert_eq!(a.runs_with_miss, Some(11));
    // Not retargeted, sorted: 100, 200, 300, 500, 600, 700, 900, 1000; median (rank 3.5)
    // 550 m; rank 6.3: 900 + 0.3 · 100; rank 6.65: 900 + 0.65 · 100.
    assert_eq!(a.miss_cep50_m, Some(550.0));
    let close = |v: Option<f64>, x: f64| (v.unwrap() - x).abs() < 1e-9;
    assert!(close(a.miss_cep90_m, 930.0), "{:?}", a.miss_cep90_m);
    assert!(close(a.miss_p95_m, 965.0), "{:?}", a.miss_p95_m);
    assert_eq!(a.miss_max_m, Some(1000.0));
    assert_eq!(a.runs_within_1km, Some(10));
    assert_eq!(a.runs_retargeted, Some(3));
    // Retargeted 400, 800, 2500 m: 4, 8, 25 m from their aim points.
    assert_eq!(a.retargeted_miss_from_aim_max_m, Some(25.0));
    let json = serde_json::to_value(&a).unwrap();
    assert_eq!(json["miss_cep50_m"], 550.0);

    // No run with a miss: every key null.
    let none = LandingAggregate::from_records(&records[11..]);
    assert_eq!(none, LandingAggregate::default());
    assert!(serde_json::to_value(&none)
        .unwrap()
        .as_object()
        .unwrap()
        .values()
        .all(serde_json::Value::is_null));
}

#[test]
fn floats_format_shortest_and_read_back() {
    for x in [0.1, 1.0, -3.5e-9, 6843.123456789, 1e300, f64::MIN_POSITIVE] {
        assert_eq!(fmt_f64(x).parse::<f64>().unwrap(), x);
    }
    assert_eq!(fmt_f64(f64::NAN), "NaN");
    assert!(fmt_f64(f64::NAN).parse::<f64>().unwrap().is_nan());
    assert_eq!(run_file_index("run_00012.json"), Some((12, true)));
    assert_eq!(run_file_index("run_00012.series.csv"), Some((12, false)));
    assert_eq!(run_file_index("run_x.json"), None);
}

/// The typed errors: each variant that a cheap call reaches, reached, and its message
/// (what, where, how to fix) as the former `String` errors gave it.
mod errors {
    use std::path::{Path, PathBuf};

    use super::super::curves::read_series;
    use super::super::directory::write_file;
    use super::super::*;
    use crate::scenario::{self, LoadedScenario};

    const FORCE_HELP: &str = "choose another --out (a new or empty directory), or pass --force to write the campaign into this one (its run files, campaign.json, scenario.toml, aggregate.json and curves.csv are replaced; other files stay)";

    fn ballistic() -> LoadedScenario {
        scenario::load("ballistic").unwrap()
    }

    fn options(out: &Path) -> CampaignOptions {
        CampaignOptions {
            base_seed: 7,
            first_run: 0,
            runs: 2,
            shard: Shard::ALL,
            jobs: 1,
            out: out.to_path_buf(),
            progress: false,
            force: false,
            record_logs: false,
            worker_nice: 0,
        }
    }

    fn campaign_err(options: &CampaignOptions) -> String {
        run_campaign(&ballistic(), options).unwrap_err().to_string()
    }

    /// A directory holding only the `campaign.json` of `campaign`.
    fn campaign_dir(parent: &Path, name: &str, campaign: &Campaign) -> PathBuf {
        let dir = parent.join(name);
        std::fs::create_dir_all(&dir).unwrap();
        let json = serde_json::to_string_pretty(campaign).unwrap() + "\n";
        std::fs::write(dir.join("campaign.json"), json).unwrap();
        dir
    }

    fn shard(index: u64, count: u64) -> Campaign {
        Campaign::new(&ballistic(), 7, 0, 2, Shard { index, count })
    }

    #[test]
    fn options_that_fly_nothing_say_which_option_to_change() {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("mc");
        let e = "3/3".parse::<Shard>().unwrap_err();
        assert!(matches!(e, MonteCarloError::BadShard { .. }));
        assert_eq!(
            e.to_string(),
            "`3/3` is not a shard: write I/N with 0 ≤ I < N, e.g. 0/4 (Slurm: $SLURM_ARRAY_TASK_ID/N)"
        );
        assert_eq!(
            campaign_err(&CampaignOptions {
                runs: 0,
                ..options(&out)
            }),
            "--runs must be at least 1"
        );
        assert_eq!(
            campaign_err(&CampaignOptions {
                first_run: u64::MAX,
                ..options(&out)
            }),
            format!(
                "--first-run {} --runs 2: the run indices would pass 2^64 − 1\n  = help: give a smaller --first-run or fewer --runs",
                u64::MAX
            )
        );
        assert_eq!(
            campaign_err(&CampaignOptions {
                shard: Shard { index: 2, count: 3 },
                ..options(&out)
            }),
            "shard 2/3 of runs 0..2 holds no run\n  = help: use fewer shards than runs"
        );
        assert!(!out.exists(), "nothing is written when the options are refused");
    }

    #[test]
    fn an_output_directory_that_is_not_this_campaigns_is_refused_with_the_way_out() {
        let tmp = tempfile::tempdir().unwrap();
        let file = tmp.path().join("file");
        std::fs::write(&file, "x").unwrap();
        assert_eq!(
            campaign_err(&options(&file)),
            format!(
                "--out {}: that is a file, not a directory\n  = help: choose another --out (a new or empty directory)",
                file.display()
            )
        );

        let garbled = tmp.path().join("garbled");
        std::fs::create_dir(&garbled).unwrap();
        std::fs::write(garbled.join("campaign.json"), "{").unwrap();
        let e = run_campaign(&ballistic(), &options(&garbled)).unwrap_err();
        assert!(std::error::Error::source(&e).is_some(), "{e:?}");
        assert_eq!(
            e.to_string(),
            format!(
                "{} holds a campaign.json that does not read ({}:1:1: not a campaign file: EOF while parsing an object at line 1 column 1)\n  = help: {FORCE_HELP}",
                garbled.display(),
                garbled.join("campaign.json").display()
            )
        );

        let other = campaign_dir(tmp.path(), "other", &Campaign::new(&ballistic(), 8, 0, 2, Shard::ALL));
        assert_eq!(
            campaign_err(&options(&other)),
            format!(
                "{} holds another campaign (base seed 8 vs 7)\n  = help: choose another --out, or pass --force to replace it",
                other.display()
            )
        );

        let foreign = tmp.path().join("foreign");
        std::fs::create_dir(&foreign).unwrap();
        for name in ["a", "b", "c", "d", "e", "f"] {
            std::fs::write(foreign.join(name), "").unwrap();
        }
        assert_eq!(
            campaign_err(&options(&foreign)),
            format!(
                "{} is not a campaign directory: it holds no campaign.json but other files (a, b, c, d, e, …)\n  = help: {FORCE_HELP}",
                foreign.display()
            )
        );
    }

    #[test]
    fn campaign_files_that_do_not_read_name_the_file_and_what_to_give() {
        let tmp = tempfile::tempdir().unwrap();
        let e = read_campaign(tmp.path()).unwrap_err();
        assert!(matches!(e, MonteCarloError::ReadCampaign { .. }));
        assert!(std::error::Error::source(&e).is_some());
        assert_eq!(
            e.to_string(),
            format!(
                "cannot read {}: No such file or directory (os error 2)\n  = help: give the --out directory of a `sil monte-carlo` run (it holds campaign.json and runs/)",
                tmp.path().join("campaign.json").display()
            )
        );
        std::fs::write(tmp.path().join("campaign.json"), "[]").unwrap();
        let e = read_campaign(tmp.path()).unwrap_err();
        assert!(matches!(e, MonteCarloError::ParseCampaign { .. }));
        let json = serde_json::from_str::<Campaign>("[]").unwrap_err();
        assert_eq!(
            e.to_string(),
            format!(
                "{}:1:2: not a campaign file: {json}\n  = help: the file was not written by this version of sil, or is damaged",
                tmp.path().join("campaign.json").display()
            )
        );

        let nowhere = tmp.path().join("no-such-dir").join("f");
        let e = write_file(&nowhere, "").unwrap_err();
        assert!(std::error::Error::source(&e).is_some());
        assert_eq!(
            e.to_string(),
            format!(
                "cannot write {}: No such file or directory (os error 2)\n  = help: check that the directory is writable (or choose another --out)",
                nowhere.display()
            )
        );
    }

    #[test]
    fn damaged_records_and_series_name_the_file_and_line() {
        let tmp = tempfile::tempdir().unwrap();
        let campaign = Campaign::new(&ballistic(), 7, 0, 1, Shard::ALL);
        let dir = campaign_dir(tmp.path(), "c", &campaign);
        std::fs::create_dir(dir.join("runs")).unwrap();
        let e = read_records(&dir, &campaign).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!(
                "cannot read {}: No such file or directory (os error 2)\n  = help: the run is missing; re-run the campaign (or its shard)",
                record_path(&dir, 0).display()
            )
        );
        std::fs::write(record_path(&dir, 0), "x").unwrap();
        let e = read_records(&dir, &campaign).unwrap_err().to_string();
        let want = format!(
            "{}:1:1: not a run record: expected value at line 1 column 1\n  = help: the file is damaged; re-fly run 0 alone and copy its files back: `sil monte-carlo --scenario SCENARIO --seed 7 --first-run 0 --runs 1 --out ",
            record_path(&dir, 0).display()
        );
        assert!(e.starts_with(&want), "{e}");
        let record = RunRecord {
            index: 1,
            seed: run_seed(7, 1),
            dispersed: Vec::new(),
            summary: None,
            error: Some("x".to_owned()),
        };
        std::fs::write(record_path(&dir, 0), serde_json::to_string(&record).unwrap()).unwrap();
        let e = read_records(&dir, &campaign).unwrap_err().to_string();
        let want = format!(
            "{}: holds run 1 with seed {}, expected run 0 with seed {}\n  = help: the file belongs to another campaign or run; re-fly run 0 alone",
            record_path(&dir, 0).display(),
            run_seed(7, 1),
            run_seed(7, 0)
        );
        assert!(e.starts_with(&want), "{e}");

        let series = dir.join("s.csv");
        assert!(read_series(&series)
            .unwrap_err()
            .to_string()
            .ends_with(": No such file or directory (os error 2)\n  = help: every run that flew has its series file beside its record"));
        std::fs::write(&series, "t\n").unwrap();
        assert_eq!(
            read_series(&series).unwrap_err().to_string(),
            format!(
                "{}:1: unexpected header (expected `{}`)\n  = help: the file was not written by this version of sil; re-run the campaign",
                series.display(),
                super::super::curves::series_header()
            )
        );
        let header = super::super::curves::series_header();
        std::fs::write(&series, format!("{header}\n1,2\n")).unwrap();
        assert_eq!(
            read_series(&series).unwrap_err().to_string(),
            format!(
                "{}:2: not a row of {} numbers\n  = help: the file is damaged; re-run this run",
                series.display(),
                crate::series::CHANNELS.len() + 1
            )
        );
        // A record that flew, whose series is off the 1 Hz grid.
        let record = RunRecord {
            index: 0,
            seed: run_seed(7, 0),
            summary: Some(serde_json::json!({})),
            error: None,
            ..record
        };
        std::fs::write(record_path(&dir, 0), serde_json::to_string(&record).unwrap()).unwrap();
        let row = vec!["0"; crate::series::CHANNELS.len()].join(",");
        std::fs::write(series_path(&dir, 0), format!("{header}\n0.5,{row}\n")).unwrap();
        assert_eq!(
            write_aggregate(&dir, &campaign).unwrap_err().to_string(),
            format!(
                "{}:2: time 0.5 s is not sample 0 of the 1 Hz grid\n  = help: the file is damaged; re-run this run",
                series_path(&dir, 0).display()
            )
        );
    }

    #[test]
    fn a_merge_of_what_is_not_one_whole_campaign_says_what_to_give() {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("merged");
        let merge_err = |dirs: &[PathBuf]| merge(dirs, &out, false).unwrap_err().to_string();
        assert_eq!(merge_err(&[]), "give at least one shard directory");

        let s0 = campaign_dir(tmp.path(), "s0", &shard(0, 2));
        let s0_again = campaign_dir(tmp.path(), "s0b", &shard(0, 2));
        let s1 = campaign_dir(tmp.path(), "s1", &shard(1, 2));
        let other = campaign_dir(
            tmp.path(),
            "other",
            &Campaign::new(&ballistic(), 7, 0, 3, Shard { index: 1, count: 2 }),
        );
        assert_eq!(
            merge_err(&[s0.clone(), other]),
            format!(
                "{} and {} are not shards of the same campaign: runs 2 vs 3\n  = help: merge only the directories of one `sil monte-carlo` campaign (same scenario file, --seed, --first-run, --runs and shard count)",
                s0.display(),
                tmp.path().join("other").display()
            )
        );
        let e = merge(&[s0.clone(), s1.clone()], &s0, false).unwrap_err();
        assert!(matches!(e, MonteCarloError::MergeOverwrites { .. }));
        assert!(std::error::Error::source(&e).is_some());
        assert!(
            e.to_string().starts_with(&format!(
                "--out {}: the merge writes {}, which is the same directory as",
                s0.display(),
                s0.display()
            )),
            "{e}"
        );
        assert_eq!(
            merge_err(&[s0.clone(), s0_again.clone()]),
            format!(
                "shard 0/2 is given twice: {} and {}\n  = help: give each shard's directory once",
                s0.display(),
                s0_again.display()
            )
        );
        assert_eq!(
            merge_err(std::slice::from_ref(&s1)),
            "shard(s) 0/2 of the campaign are missing\n  = help: give the directories of all 2 shards"
        );
        let e = merge(&[s0.clone(), s1.clone()], &out, false).unwrap_err();
        assert!(std::error::Error::source(&e).is_some());
        assert!(
            e.to_string()
                .starts_with(&format!("cannot read the directory {}: ", s0.join("runs").display())),
            "{e}"
        );
        assert!(e
            .to_string()
            .ends_with("\n  = help: a shard directory holds campaign.json and runs/"));
        for d in [&s0, &s1] {
            std::fs::create_dir(d.join("runs")).unwrap();
        }
        std::fs::write(s0.join("runs").join("run_00001.json"), "").unwrap();
        std::fs::write(s0.join("runs").join("run_00009.json"), "").unwrap();
        assert_eq!(
            merge_err(&[s0.clone(), s1.clone()]),
            format!(
                "{}: run 1 is not a run of shard 0/2 (it belongs to shard 1/2)\n  = help: remove the file, or re-run the shard into a clean directory",
                s0.join("runs").join("run_00001.json").display()
            )
        );
        std::fs::remove_file(s0.join("runs").join("run_00001.json")).unwrap();
        assert_eq!(
            merge_err(&[s0.clone(), s1.clone()]),
            format!(
                "{}: run 9 is not a run of shard 0/2 (the campaign has runs 0..2)\n  = help: remove the file, or re-run the shard into a clean directory",
                s0.join("runs").join("run_00009.json").display()
            )
        );
        std::fs::remove_file(s0.join("runs").join("run_00009.json")).unwrap();
        assert_eq!(
            merge_err(&[s0.clone(), s1]),
            format!(
                "{}: shard 0/2 lacks the records of 1 run(s): 0\n  = help: the shard did not finish; re-run it (same arguments)",
                s0.display()
            )
        );
    }

    #[test]
    fn errors_built_from_other_errors_keep_their_text() {
        let json = serde_json::from_str::<u8>("x").unwrap_err();
        let text = json.to_string();
        let e = MonteCarloError::from(json);
        assert_eq!(e.to_string(), text);
        assert!(std::error::Error::source(&e).is_some());
        let e = MonteCarloError::Dispersion {
            origin: crate::scenario::ScenarioOrigin::Builtin("ballistic"),
            error: crate::dispersion::DispersionError {
                index: 0,
                field: "key",
                key: "x".to_owned(),
                message: "no such key".to_owned(),
                help: String::new(),
            },
        };
        assert_eq!(e.to_string(), "builtin:ballistic: no such key");
    }
}
