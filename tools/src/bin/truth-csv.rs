//! `truth-csv LOG.mcap [EVERY_N]`: the plant truth of a log as CSV on stdout (one row per
//! truth record, or every N-th), for plotting. Nested arrays become `name_0, name_1, …`.

use std::process::ExitCode;

fn flatten(prefix: &str, v: &serde_json::Value, out: &mut Vec<(String, String)>) {
    match v {
        serde_json::Value::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                flatten(&format!("{prefix}_{i}"), item, out);
            }
        }
        serde_json::Value::Object(map) => {
            for (k, item) in map {
                let name = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}_{k}")
                };
                flatten(&name, item, out);
            }
        }
        other => out.push((prefix.to_owned(), other.to_string())),
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    let Some(path) = args.get(1) else {
        eprintln!("usage: truth-csv LOG.mcap [EVERY_N]");
        return ExitCode::from(2);
    };
    let every: usize = match args.get(2).map(|s| s.parse()) {
        None => 1,
        Some(Ok(n)) if n > 0 => n,
        Some(_) => {
            eprintln!("error: EVERY_N must be a positive whole number, got {:?}", args[2]);
            return ExitCode::from(2);
        }
    };
    let log = match sil::log::read_log(std::path::Path::new(path)) {
        Ok(l) => l,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let mut header_done = false;
    for (i, m) in log
        .messages
        .iter()
        .filter(|m| m.topic == sil::log::TRUTH_TOPIC)
        .enumerate()
    {
        if i % every != 0 {
            continue;
        }
        let Ok(v) = serde_json::from_slice::<serde_json::Value>(&m.data) else {
            eprintln!("error: truth record {i} is not JSON");
            return ExitCode::FAILURE;
        };
        let mut cols = Vec::new();
        flatten("", &v, &mut cols);
        if !header_done {
            println!("{}", cols.iter().map(|(k, _)| k.as_str()).collect::<Vec<_>>().join(","));
            header_done = true;
        }
        println!("{}", cols.iter().map(|(_, v)| v.as_str()).collect::<Vec<_>>().join(","));
    }
    ExitCode::SUCCESS
}
