//! Monte Carlo campaigns: seeds, dispersions, sharding and merging (short 60 s flights).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use sil::dispersion::{self, Law};
use sil::monte_carlo::run_seed;
use sil::scenario::{self, ScenarioOrigin};

fn sil() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sil"))
}

fn ok(out: &Output) -> &Output {
    assert!(
        out.status.success(),
        "exit {:?}\nstdout:\n{}\nstderr:\n{}",
        out.status.code(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

const DISPERSIONS: &str = r#"
[[dispersion]]
key = "plant.geometry.payload_mass_kg"
distribution = "normal"
sigma_pct = 5.0
truncate_sigma = 3.0

[[dispersion]]
key = "initial.velocity_ned_mps[0]"
distribution = "uniform"
half_width_pct = 10.0
"#;

/// The built-in `ballistic` scenario, 60 s long, in the gust wind (so the seed matters),
/// plus `extra` at the end.
fn short_ballistic(extra: &str, max_time_s: f64) -> String {
    let src = scenario::builtins().iter().find(|(n, _)| *n == "ballistic").unwrap().1;
    assert!(src.contains("max_time_s = 20000.0"));
    assert!(src.contains("[plant.gust_wind]\nenabled = false"));
    let src = src
        .replace("max_time_s = 20000.0", &format!("max_time_s = {max_time_s:.1}"))
        .replace(
            "[plant.gust_wind]\nenabled = false",
            "[plant.gust_wind]\nenabled = true",
        );
    format!("{src}{extra}")
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn mc(scenario: &Path, out: &Path, args: &[&str]) -> Output {
    sil()
        .args(["monte-carlo", "--quiet", "--scenario"])
        .arg(scenario)
        .arg("--out")
        .arg(out)
        .args(args)
        .output()
        .unwrap()
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_str(&read(p)).unwrap()
}

#[test]
fn shards_merge_byte_for_byte_and_run_k_alone_reproduces_its_record() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let sc = write(d, "short.toml", &short_ballistic(DISPERSIONS, 60.0));
    let (all, s0, s1, merged, k3) = (
        d.join("all"),
        d.join("s0"),
        d.join("s1"),
        d.join("merged"),
        d.join("k3"),
    );
    ok(&mc(&sc, &all, &["--runs", "6", "--seed", "42", "--jobs", "2"]));
    ok(&mc(
        &sc,
        &s0,
        &["--runs", "6", "--seed", "42", "--jobs", "1", "--shard", "0/2"],
    ));
    ok(&mc(
        &sc,
        &s1,
        &["--runs", "6", "--seed", "42", "--jobs", "2", "--shard", "1/2"],
    ));
    let m = sil()
        .arg("mc-merge")
        .arg(&s1)
        .arg(&s0)
        .arg("--out")
        .arg(&merged)
        .output()
        .unwrap();
    ok(&m);

    // A shard holds exactly its runs.
    assert!(s0.join("runs/run_00004.json").exists() && !s0.join("runs/run_00001.json").exists());
    assert!(s1.join("runs/run_00005.series.csv").exists() && !s1.join("runs/run_00002.json").exists());
    // Merged = unsharded, byte for byte.
    for f in [
        "aggregate.json",
        "curves.csv",
        "campaign.json",
        "scenario.toml",
        "runs/run_00000.json",
        "runs/run_00005.series.csv",
    ] {
        assert_eq!(read(&all.join(f)), read(&merged.join(f)), "{f} differs");
    }
    assert_eq!(read(&all.join("scenario.toml")), read(&sc));

    // Each record: its index, the derived seed, the drawn values within their laws.
    let records: Vec<serde_json::Value> = (0..6)
        .map(|i| json(&all.join(format!("runs/run_{i:05}.json"))))
        .collect();
    for (i, r) in records.iter().enumerate() {
        assert_eq!(r["index"], i as u64);
        assert_eq!(r["seed"].as_u64().unwrap(), run_seed(42, i as u64));
        assert!(r["error"].is_null());
        assert!(r["summary"].get("wall_time_s").is_none(), "no wall clock in results");
        let mass = r["dispersed"][0]["value"].as_f64().unwrap();
        assert_eq!(r["dispersed"][0]["key"], "plant.geometry.payload_mass_kg");
        assert_eq!(r["dispersed"][0]["nominal"], 200.0);
        assert!((170.0..=230.0).contains(&mass), "{mass}");
        let v = r["dispersed"][1]["value"].as_f64().unwrap();
        assert!((9.0..=11.0).contains(&v), "{v}");
        assert!((r["summary"]["sim_time_s"].as_f64().unwrap() - 60.0).abs() < 1e-6);
        assert_eq!(r["summary"]["touched_down"], false);
    }
    assert_ne!(records[0]["dispersed"], records[1]["dispersed"]);
    assert_ne!(
        records[0]["summary"]["max_abs_east_m"],
        records[1]["summary"]["max_abs_east_m"]
    );

    // The aggregate, against the records.
    let agg = json(&all.join("aggregate.json"));
    assert_eq!(agg["runs"], 6);
    assert_eq!(agg["runs_ok"], 6);
    assert_eq!(agg["base_seed"], 42);
    let east: Vec<f64> = records
        .iter()
        .map(|r| r["summary"]["max_abs_east_m"].as_f64().unwrap())
        .collect();
    let st = &agg["summary"]["max_abs_east_m"];
    assert_eq!(st["count"], 6);
    assert_eq!(st["skipped"], 0);
    let mean = east.iter().sum::<f64>() / 6.0;
    assert_eq!(st["mean"].as_f64().unwrap(), mean);
    let std = (east.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / 5.0).sqrt();
    assert_eq!(st["std"].as_f64().unwrap(), std);
    let (imax, max) = east
        .iter()
        .copied()
        .enumerate()
        .fold((0, f64::MIN), |a, (i, x)| if x > a.1 { (i, x) } else { a });
    assert_eq!(st["max"].as_f64().unwrap(), max);
    assert_eq!(st["max_run"], imax as u64);
    // Null figures (no touchdown in 60 s) are skipped and counted.
    assert_eq!(agg["summary"]["descent_time_s"]["count"], 0);
    assert_eq!(agg["summary"]["descent_time_s"]["skipped"], 6);
    assert!(agg["summary"]["descent_time_s"]["mean"].is_null());
    assert_eq!(agg["summary"]["touched_down"]["mean"], 0.0);
    let masses: Vec<f64> = records
        .iter()
        .map(|r| r["dispersed"][0]["value"].as_f64().unwrap())
        .collect();
    assert_eq!(
        agg["dispersed"]["plant.geometry.payload_mass_kg"]["min"]
            .as_f64()
            .unwrap(),
        masses.iter().copied().fold(f64::MAX, f64::min)
    );

    // curves.csv: one row per second over the 6 runs; altitude mean/min/max of the runs.
    let curves = read(&all.join("curves.csv"));
    let mut lines = curves.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        &header[..5],
        &["time_s", "runs", "altitude_m_mean", "altitude_m_min", "altitude_m_max"]
    );
    assert_eq!(header.len(), 2 + 3 * sil::series::CHANNELS.len());
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 60);
    let series: Vec<Vec<Vec<f64>>> = (0..6)
        .map(|i| {
            read(&all.join(format!("runs/run_{i:05}.series.csv")))
                .lines()
                .skip(1)
                .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
                .collect()
        })
        .collect();
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row[0], k as f64);
        assert_eq!(row[1], 6.0);
        let alt: Vec<f64> = series.iter().map(|s| s[k][1]).collect();
        assert_eq!(row[2], alt.iter().sum::<f64>() / 6.0, "t = {k} s");
        assert_eq!(row[3], alt.iter().copied().fold(f64::MAX, f64::min));
        assert_eq!(row[4], alt.iter().copied().fold(f64::MIN, f64::max));
    }
    assert!(rows[59][2] < 40_000.0 && rows[59][2] > 30_000.0, "{}", rows[59][2]);

    // Run 3 alone (`--first-run 3 --runs 1`) gives the same record, byte for byte.
    ok(&mc(&sc, &k3, &["--runs", "1", "--first-run", "3", "--seed", "42"]));
    assert_eq!(
        read(&k3.join("runs/run_00003.json")),
        read(&all.join("runs/run_00003.json"))
    );
    assert_eq!(
        read(&k3.join("runs/run_00003.series.csv")),
        read(&all.join("runs/run_00003.series.csv"))
    );
    assert!(!k3.join("runs/run_00000.json").exists());

    // With `--log` the same record, and the run's log, whose summary is the record's.
    let k3_log = k3.with_file_name("k3-log");
    ok(&mc(
        &sc,
        &k3_log,
        &["--runs", "1", "--first-run", "3", "--seed", "42", "--log"],
    ));
    assert_eq!(
        read(&k3_log.join("runs/run_00003.json")),
        read(&all.join("runs/run_00003.json"))
    );
    let from_log = sil::review::summary_from_log(&k3_log.join("runs/run_00003.mcap")).unwrap();
    assert!(from_log.damage.is_none());
    assert_eq!(
        summary_without_wall_time(&serde_json::to_value(&from_log.summary).unwrap()),
        summary_without_wall_time(&json(&all.join("runs/run_00003.json"))["summary"])
    );
    assert!(!all.join("runs/run_00003.mcap").exists());
}

fn summary_without_wall_time(v: &serde_json::Value) -> serde_json::Value {
    let mut v = v.clone();
    v.as_object_mut().unwrap().remove("wall_time_s");
    v
}

#[test]
fn sil_run_with_the_derived_seed_reproduces_a_run_and_ignores_dispersions() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let nominal = write(d, "nominal.toml", &short_ballistic("", 60.0));
    let dispersed = write(d, "dispersed.toml", &short_ballistic(DISPERSIONS, 60.0));
    let out = d.join("mc");
    let campaign = mc(&nominal, &out, &["--runs", "2", "--seed", "7"]);
    ok(&campaign);
    let record = json(&out.join("runs/run_00001.json"));
    let seed = record["seed"].as_u64().unwrap();
    assert_eq!(seed, run_seed(7, 1));
    assert_eq!(record["dispersed"], serde_json::json!([]));
    // The seeds are printed.
    let loud = sil()
        .args(["monte-carlo", "--scenario"])
        .arg(&nominal)
        .args(["--runs", "1", "--first-run", "1", "--seed", "7", "--out"])
        .arg(d.join("mc-loud"))
        .output()
        .unwrap();
    ok(&loud);
    assert!(
        String::from_utf8_lossy(&loud.stdout).contains(&format!("run 00001  seed {seed:>20}  ok")),
        "{}",
        String::from_utf8_lossy(&loud.stdout)
    );

    let fly = |path: &Path| {
        let out = sil()
            .args(["run", "--quiet", "--scenario"])
            .arg(path)
            .args(["--seed", &seed.to_string()])
            .output()
            .unwrap();
        ok(&out);
        summary_without_wall_time(&serde_json::from_slice(&out.stdout).unwrap())
    };
    let alone = fly(&nominal);
    assert_eq!(alone, record["summary"], "sil run --seed <derived> reproduces run 1");
    // `sil run` flies the nominal values of a scenario with dispersions.
    assert_eq!(fly(&dispersed), alone);
    // Another run index is another seed and another flight.
    let r0 = json(&out.join("runs/run_00000.json"));
    assert_ne!(r0["summary"]["max_abs_east_m"], record["summary"]["max_abs_east_m"]);
}

#[test]
fn dispersions_draw_the_declared_laws() {
    let text = short_ballistic(
        &format!(
            "{DISPERSIONS}
[[dispersion]]
key = \"fsw.vehicle.span_m\"
distribution = \"normal\"
sigma = 0.1

[[dispersion]]
key = \"plant.sensors.airspeed_sigma_mps\"
distribution = \"uniform\"
min = 0.1
max = 0.3
"
        ),
        60.0,
    );
    let loaded = scenario::parse(&text, ScenarioOrigin::File("t.toml".into())).expect("valid");
    // `sil run` flies the nominal values.
    assert_eq!(loaded.scenario.plant.geometry.payload_mass_kg, 200.0);
    let resolved = dispersion::resolve_all(&loaded.scenario).unwrap();
    assert_eq!(resolved.len(), 4);
    assert_eq!(
        resolved[0].law,
        Law::Normal {
            mean: 200.0,
            sigma: 10.0,
            truncate_sigma: Some(3.0)
        }
    );
    assert_eq!(resolved[1].law, Law::Uniform { min: 9.0, max: 11.0 });
    assert_eq!(resolved[2].nominal, f64::from(3.07f32));

    let n = 200;
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); 4];
    for i in 0..n {
        let seed = run_seed(123, i);
        let (drawn, sc) = dispersion::disperse(&loaded, &resolved, seed);
        let sc = sc.expect("dispersed scenario is valid").scenario;
        // The flown parameters are the recorded values; the others stay nominal.
        assert_eq!(sc.plant.geometry.payload_mass_kg, drawn[0].value);
        assert_eq!(sc.initial.velocity_ned_mps[0], drawn[1].value);
        assert_eq!(f64::from(sc.fsw.vehicle.span_m), drawn[2].value);
        assert_eq!(sc.plant.sensors.airspeed_sigma_mps, drawn[3].value);
        assert_eq!(
            f64::from(sc.fsw.vehicle.payload_mass_kg),
            200.0,
            "on-board model stays nominal"
        );
        assert_eq!(sc.plant.geometry.span_m, 3.07, "truth span stays nominal");
        assert_eq!(sc.initial.velocity_ned_mps[1..], [0.0, 3.0]);
        // Same seed, same draws.
        assert_eq!(dispersion::disperse(&loaded, &resolved, seed).0, drawn);
        for (c, d) in cols.iter_mut().zip(&drawn) {
            c.push(d.value);
        }
    }
    let moments = |x: &[f64]| {
        let m = x.iter().sum::<f64>() / x.len() as f64;
        let s = (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (x.len() - 1) as f64).sqrt();
        (m, s)
    };
    // Normal 200 kg ± 5 % (σ = 10 kg), truncated at 3σ: mean within 3σ/√n, σ within 15 %.
    let (m, s) = moments(&cols[0]);
    assert!((m - 200.0).abs() < 3.0 * 10.0 / (n as f64).sqrt(), "mass mean {m}");
    assert!((s / 10.0 - 1.0).abs() < 0.15, "mass σ {s}");
    assert!(cols[0].iter().all(|x| (170.0..=230.0).contains(x)));
    // Uniform 10 ± 10 %: within [9, 11], mean 10, σ = 2/√12.
    let (m, s) = moments(&cols[1]);
    let su = 2.0 / 12f64.sqrt();
    assert!((m - 10.0).abs() < 3.0 * su / (n as f64).sqrt(), "velocity mean {m}");
    assert!((s / su - 1.0).abs() < 0.15, "velocity σ {s}");
    assert!(cols[1].iter().all(|x| (9.0..=11.0).contains(x)));
    // Absolute σ on an f32 key of the on-board model.
    let (m, s) = moments(&cols[2]);
    assert!((m - 3.07).abs() < 3.0 * 0.1 / (n as f64).sqrt(), "span mean {m}");
    assert!((s / 0.1 - 1.0).abs() < 0.15, "span σ {s}");
    let (m, _) = moments(&cols[3]);
    assert!(
        (m - 0.2).abs() < 3.0 * (0.2 / 12f64.sqrt()) / (n as f64).sqrt(),
        "sensor σ mean {m}"
    );
    assert!(cols[3].iter().all(|x| (0.1..=0.3).contains(x)));
}

/// Line (1-based) of the first occurrence of `needle` in `text`.
fn line_of(text: &str, needle: &str) -> usize {
    text[..text.find(needle).expect(needle)].matches('\n').count() + 1
}

#[test]
fn bad_dispersions_are_errors_at_their_line() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let cases: [(&str, &str, &[&str]); 5] = [
        (
            "key = \"plant.geometry.payload_mass_kgg\"\ndistribution = \"normal\"\nsigma = 1.0\n",
            "plant.geometry.payload_mass_kgg",
            &["has no key `payload_mass_kgg`", "payload_mass_kg", "help:"],
        ),
        (
            "key = \"fsw.guidance.mode\"\ndistribution = \"normal\"\nsigma = 1.0\n",
            "fsw.guidance.mode",
            &["is a string", "not a number"],
        ),
        (
            "key = \"initial.velocity_ned_mps\"\ndistribution = \"uniform\"\nmin = 1.0\nmax = 2.0\n",
            "initial.velocity_ned_mps",
            &["is an array", "initial.velocity_ned_mps[0]"],
        ),
        (
            "key = \"plant.geometry.span_m\"\ndistribution = \"normal\"\nsigma = -1.0\n",
            "sigma = -1.0",
            &["negative"],
        ),
        (
            "key = \"plant.geometry.span_m\"\ndistribution = \"uniform\"\nsigma = 1.0\n",
            "sigma = 1.0",
            &["does not apply to a uniform"],
        ),
    ];
    for (i, (entry, at, words)) in cases.iter().enumerate() {
        let text = short_ballistic(&format!("\n[[dispersion]]\n{entry}"), 60.0);
        let line = line_of(&text[text.find("[[dispersion]]").unwrap()..], at)
            + text[..text.find("[[dispersion]]").unwrap()].matches('\n').count();
        let path = write(d, &format!("bad{i}.toml"), &text);
        let out = mc(&path, &d.join(format!("o{i}")), &["--runs", "2"]);
        assert_eq!(out.status.code(), Some(1), "case {i}");
        let err = stderr(&out);
        assert!(
            err.contains(&format!("bad{i}.toml:{line}:")),
            "case {i}: line {line}: {err}"
        );
        for w in *words {
            assert!(err.contains(w), "case {i}: `{w}` in {err}");
        }
        assert!(!err.contains("panicked"), "{err}");
        // `sil run` checks the dispersions as well.
        let run = sil()
            .args(["run", "--quiet", "--scenario"])
            .arg(&path)
            .output()
            .unwrap();
        assert_eq!(run.status.code(), Some(1), "case {i}");
        assert!(
            stderr(&run).contains(&format!("bad{i}.toml:{line}:")),
            "{}",
            stderr(&run)
        );
    }
    // Wrong CLI arguments: usage errors.
    let sc = write(d, "ok.toml", &short_ballistic("", 2.0));
    for args in [
        &["--runs", "0"][..],
        &["--runs", "2", "--shard", "2/2"],
        &["--runs", "2", "--jobs", "0"],
    ] {
        let out = mc(&sc, &d.join("x"), args);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
        assert!(stderr(&out).contains(args[args.len() - 2]), "{}", stderr(&out));
    }
}

#[test]
fn mc_merge_refuses_what_is_not_one_campaign() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let sc = write(d, "tiny.toml", &short_ballistic("", 2.0));
    let other = write(d, "other.toml", &short_ballistic(DISPERSIONS, 2.0));
    let run = |dir: &str, scenario: &Path, args: &[&str]| {
        ok(&mc(scenario, &d.join(dir), args));
        d.join(dir)
    };
    let a0 = run("a0", &sc, &["--runs", "4", "--shard", "0/2"]);
    let a1 = run("a1", &sc, &["--runs", "4", "--shard", "1/2"]);
    let b1 = run("b1", &sc, &["--runs", "4", "--shard", "1/2", "--seed", "9"]);
    let c1 = run("c1", &other, &["--runs", "4", "--shard", "1/2"]);
    let merge = |dirs: &[&Path], out: &str| {
        let mut cmd = sil();
        cmd.arg("mc-merge");
        for x in dirs {
            cmd.arg(x);
        }
        cmd.arg("--out").arg(d.join(out)).output().unwrap()
    };
    let refused = |out: Output, words: &[&str]| {
        assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
        let err = stderr(&out);
        for w in words {
            assert!(err.contains(w), "`{w}` in {err}");
        }
        assert!(!err.contains("panicked"), "{err}");
    };
    refused(
        merge(&[&a0, &b1], "m1"),
        &["not shards of the same campaign", "base seed 0 vs 9"],
    );
    refused(
        merge(&[&a0, &c1], "m2"),
        &["not shards of the same campaign", "scenario source"],
    );
    refused(merge(&[&a0], "m3"), &["shard(s) 1/2", "missing"]);
    refused(merge(&[&a0, &a0, &a1], "m4"), &["shard 0/2 is given twice"]);
    refused(merge(&[&a0, &d.join("nowhere")], "m5"), &["nowhere", "campaign.json"]);
    // A missing run and a stray run.
    std::fs::rename(a1.join("runs/run_00003.json"), d.join("run_00003.json")).unwrap();
    refused(merge(&[&a0, &a1], "m6"), &["lacks the records of 1 run(s): 3"]);
    std::fs::rename(d.join("run_00003.json"), a1.join("runs/run_00002.json")).unwrap();
    refused(
        merge(&[&a0, &a1], "m7"),
        &["run 2 is not a run of shard 1/2", "shard 0/2"],
    );
    std::fs::rename(a1.join("runs/run_00002.json"), a1.join("runs/run_00003.json")).unwrap();
    // Repaired: merges.
    let m = merge(&[&a0, &a1], "m8");
    ok(&m);
    assert_eq!(json(&d.join("m8/aggregate.json"))["runs_ok"], 4);
    // An output directory of another campaign is not overwritten without --force.
    let out = mc(&sc, &d.join("m8"), &["--runs", "3"]);
    refused(out, &["holds another campaign", "runs 4 vs 3", "--force"]);
}
