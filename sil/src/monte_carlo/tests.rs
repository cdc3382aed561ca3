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
