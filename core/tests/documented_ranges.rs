//! The ranges `pneuservo config default` documents are the ones `Params::new` checks: for every
//! key whose comment says `> 0`, `>= 0` or `LO to HI`, the values just outside are rejected with
//! an error naming that key, and `LO` and `HI` (for `> 0`: 1e-6 and 1e6) pass that key's own
//! check.

use pneuservo_core::config::{default_config_toml, Config};
use pneuservo_core::config::params::Params;

/// What the docs allow, per key.
#[derive(Debug)]
enum Documented {
    Positive,
    NonNegative,
    /// `alternative`: the docs name a value below `lo` too (`0 (ideal) or 1 to 24`).
    Range { lo: f64, hi: f64, alternative: bool },
}

/// (dotted key, written value, documented range) for every documented key.
fn documented() -> Vec<(String, String, Documented)> {
    let mut out = Vec::new();
    let mut section = String::new();
    for line in default_config_toml().lines() {
        let bare = line.trim_start_matches('#').trim_start();
        // `[[truth.drift]]`: an array of tables, its keys set through one inline entry (`refused_key`).
        if let Some(header) = bare.strip_prefix("[[").or_else(|| bare.strip_prefix('[')) {
            section = header.split(']').next().unwrap_or_default().to_string();
            continue;
        }
        let Some((leaf, rest)) = bare.split_once(" = ") else { continue };
        let Some((value, comment)) = rest.split_once(" # ") else { continue };
        if leaf.contains(' ') {
            continue; // prose in a comment block
        }
        let key = format!("{section}.{leaf}");
        for part in comment.split([',', ';']).map(str::trim) {
            let range = match part {
                "> 0" => Some(Documented::Positive),
                ">= 0" => Some(Documented::NonNegative),
                _ => part.split_once(" to ").and_then(|(before, after)| {
                    let lo = before.split_whitespace().last()?.parse().ok()?;
                    let hi = after.split_whitespace().next()?.parse().ok()?;
                    Some(Documented::Range { lo, hi, alternative: before.contains(" or ") })
                }),
            };
            if let Some(range) = range {
                out.push((key.clone(), value.trim().to_string(), range));
            }
        }
    }
    out
}

/// `Some(key)` of the error if `key = value` is refused, `None` if accepted.
fn refused_key(key: &str, value: &str) -> Option<String> {
    let arg = match key.strip_prefix("truth.drift.") {
        // One entry that is valid but for this key.
        Some(leaf) => {
            let pairs = [("key", "\"rig.mass_kg\""), ("to", "1.0"), ("over_s", "1.0")];
            let others: Vec<String> = pairs.iter().filter(|(k, _)| *k != leaf).map(|(k, v)| format!("{k}={v}")).collect();
            format!("truth.drift=[{{{},{leaf}={value}}}]", others.join(","))
        }
        None => format!("{key}={value}"),
    };
    // The tuned profile: the keys' checks without the auto design's search, many times faster.
    let mut base = Config::default();
    base.controller.profile = pneuservo_core::config::GainProfile::Tuned;
    if key.starts_with("daq.supply.") {
        // The optional table, present, so that one of its keys can be set alone.
        base.daq.supply = Some(pneuservo_core::config::daq::ChannelConfig { subdevice: None, channel: 3, range_v: [-10.0, 10.0], gain: 1.0e5, offset: 1.0e5 });
    }
    match base.with_override(&arg) {
        Err(_) => Some(key.to_string()), // a type error names the argument
        // Two signals on one board channel are refused whatever the range says: that is not
        // the range this test checks.
        Ok(config) => Params::new(&config).err().filter(|e| !e.allowed.contains("is already")).map(|e| e.key.replace("truth.drift[0].", "truth.drift.")),
    }
}

fn number(v: f64, integer: bool) -> String {
    if integer {
        format!("{}", v as i64)
    } else {
        format!("{v:?}")
    }
}

#[test]
fn the_documented_ranges_are_the_validated_ones() {
    let keys = documented();
    assert!(keys.len() > 50, "only {} documented ranges found", keys.len());
    for (key, written, range) in keys {
        let integer = !written.contains('.') && written.parse::<i64>().is_ok();
        let rejected = |v: f64| refused_key(&key, &number(v, integer)).as_deref() == Some(key.as_str());
        let passes = |v: f64| refused_key(&key, &number(v, integer)).as_deref() != Some(key.as_str());
        match range {
            Documented::Positive => {
                assert!(rejected(0.0) && rejected(-1.0), "{key}: documented > 0, but 0 or -1 passes");
                let small = if integer { 1.0 } else { 1e-6 };
                assert!(passes(small) && passes(1e6), "{key}: documented > 0, but {small} or 1e6 is refused");
            }
            Documented::NonNegative => {
                assert!(rejected(-1.0), "{key}: documented >= 0, but -1 passes");
                assert!(passes(0.0) && passes(1e6), "{key}: documented >= 0, but 0 or 1e6 is refused");
            }
            Documented::Range { lo, hi, alternative } => {
                let step = if integer { 1.0 } else { 1e-6 * hi.abs().max(lo.abs()).max(1e-3) };
                assert!(passes(lo) && passes(hi), "{key}: documented {lo} to {hi}, but an end is refused");
                assert!(rejected(hi + step), "{key}: documented {lo} to {hi}, but {} passes", hi + step);
                if !alternative && !(integer && lo == 0.0) {
                    assert!(rejected(lo - step), "{key}: documented {lo} to {hi}, but {} passes", lo - step);
                }
            }
        }
    }
}
