//! The photon gathering options of `rpict` and `rtrace`, both the photon map manual's
//! spellings and the current man pages': `-apg file n`, `-apgb file min max`, `-apgt
//! thresh`, `-app file [n]`, `-apc file n`, `-apcb file min max`, `-apct thresh`, `-apv`,
//! `-apvb`, `-apvt` (volume maps, `radphoton::gather::volume`), `-ap file [bwidth1 [bwidth2]]`
//! (the type read from the file), `-ac pagesize` and `-aC cachesize` (photons, with `k`/`m`
//! suffixes as RADIANCE; or bytes with a `kb`/`mb`/`gb` suffix, binary units).
//! `-am` (maximum search radius) is a plain rendering option.

use crate::options::{parse_count, ArgCursor};
use anyhow::{bail, Context, Result};
use radphoton::gather::{MapRole, MapSpec, PhotonOptions};
use std::path::PathBuf;

/// Applies one photon option. `Ok(false)` when `option` is not one.
pub fn apply(option: &str, args: &mut ArgCursor, p: &mut PhotonOptions) -> Result<bool> {
    let role = match option {
        "-ap" => MapRole::FromHeader,
        "-apg" | "-apgb" => MapRole::Global,
        "-app" => MapRole::Precomputed,
        "-apc" | "-apcb" => MapRole::Caustic,
        "-apv" | "-apvb" => MapRole::Volume,
        "-apgt" => {
            p.global_threshold = threshold(option, args)?;
            return Ok(true);
        }
        "-apct" => {
            p.caustic_threshold = threshold(option, args)?;
            return Ok(true);
        }
        "-apvt" => {
            p.volume_threshold = threshold(option, args)?;
            return Ok(true);
        }
        "-ac" => {
            let v: f64 = args.value(option)?;
            if !(v.is_finite() && v > 0.0) {
                bail!("{option} {v}: expected a positive page size");
            }
            p.cache.page_size = Some(v);
            return Ok(true);
        }
        "-aC" => {
            let w = args.word(option)?;
            set_cache_size(&w, p)
                .with_context(|| format!("bad cache size \"{w}\" for option {option}"))?;
            return Ok(true);
        }
        _ => return Ok(false),
    };
    let path = PathBuf::from(args.word(option)?);
    let bandwidth = match option {
        "-apgb" | "-apcb" | "-apvb" => {
            let min = bandwidth(option, args.count(option)?)?;
            let max = bandwidth(option, args.count(option)?)?;
            Some((min, max))
        }
        "-apg" | "-apc" | "-apv" => {
            let n = bandwidth(option, args.count(option)?)?;
            Some((n, n))
        }
        // Optional numbers: `-ap file [bwidth1 [bwidth2]]`, `-app file [n]`.
        _ => match optional_count(args) {
            None => None,
            Some(n1) => {
                let n1 = bandwidth(option, n1)?;
                match optional_count(args).filter(|_| option == "-ap") {
                    Some(n2) => Some((n1, bandwidth(option, n2)?)),
                    None => Some((n1, n1)),
                }
            }
        },
    };
    if let Some((min, max)) = bandwidth {
        if min > max {
            bail!(
                "{option} {}: minimum bandwidth {min} exceeds maximum {max}",
                path.display()
            );
        }
    }
    p.maps.push(MapSpec {
        path,
        role,
        bandwidth,
        option: option.to_string(),
    });
    Ok(true)
}

/// The next word as a count, consumed only if it is one.
fn optional_count(args: &mut ArgCursor) -> Option<u64> {
    if !args.has_value() {
        return None;
    }
    let mut peek = args.clone();
    let w = peek.word("").ok()?;
    let n = parse_count(&w).ok()?;
    *args = peek;
    Some(n)
}

fn bandwidth(option: &str, n: u64) -> Result<usize> {
    if n == 0 {
        bail!("{option}: bandwidth 0: need at least one photon per estimate");
    }
    usize::try_from(n).with_context(|| format!("{option}: bandwidth {n} is too large"))
}

fn threshold(option: &str, args: &mut ArgCursor) -> Result<f64> {
    let v: f64 = args.value(option)?;
    if !(v.is_finite() && v >= 0.0) {
        bail!("{option} {v}: expected a non-negative irradiance threshold (W/m2)");
    }
    Ok(v)
}

/// `-aC`: photons (`1m` = 10^6, RADIANCE's meaning) or bytes (`64mb`, `1gb`, `512kb`).
fn set_cache_size(w: &str, p: &mut PhotonOptions) -> Result<()> {
    let lower = w.to_ascii_lowercase();
    if let Some(num) = lower.strip_suffix('b') {
        let (digits, mult) = match num.chars().last() {
            Some('k') => (&num[..num.len() - 1], 1u64 << 10),
            Some('m') => (&num[..num.len() - 1], 1 << 20),
            Some('g') => (&num[..num.len() - 1], 1 << 30),
            _ => (num, 1),
        };
        let v: f64 = digits
            .parse()
            .context("expected a number of bytes, e.g. 64mb")?;
        if !(v.is_finite() && v > 0.0) {
            bail!("expected a positive byte count");
        }
        p.cache.bytes = Some((v * mult as f64) as usize);
        p.cache.photons = None;
    } else {
        let n = parse_count(w)?;
        if n == 0 {
            bail!("expected a positive photon count");
        }
        p.cache.photons = Some(n);
        p.cache.bytes = None;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(words: &[&str]) -> Result<(PhotonOptions, Vec<String>)> {
        let mut args = ArgCursor::new(words.iter().map(|s| s.to_string()).collect())?;
        let mut p = PhotonOptions::default();
        while let Some(opt) = args.next_option() {
            if !apply(&opt, &mut args, &mut p)? {
                bail!("unknown option {opt}");
            }
        }
        Ok((p, args.rest()))
    }

    #[test]
    fn both_spellings() {
        let (p, rest) = parse(&[
            "-apg",
            "g.gpm",
            "50",
            "-apcb",
            "c.cpm",
            "20",
            "80",
            "-ap",
            "x.pm",
            "10",
            "1k",
            "-app",
            "p.ppm",
            "-ap",
            "y.pm",
            "scene.oct",
        ])
        .unwrap();
        assert_eq!(rest, ["scene.oct"]);
        let b: Vec<_> = p.maps.iter().map(|m| (m.role, m.bandwidth)).collect();
        assert_eq!(
            b,
            [
                (MapRole::Global, Some((50, 50))),
                (MapRole::Caustic, Some((20, 80))),
                (MapRole::FromHeader, Some((10, 1000))),
                (MapRole::Precomputed, None),
                (MapRole::FromHeader, None),
            ]
        );
        let (p, rest) = parse(&["-ap", "g.gpm", "50", "s.oct"]).unwrap();
        assert_eq!(p.maps[0].bandwidth, Some((50, 50)));
        assert_eq!(rest, ["s.oct"]);
    }

    #[test]
    fn thresholds_and_cache() {
        let (p, _) = parse(&["-apgt", "2.5", "-apct", "1", "-ac", "8", "-aC", "10k"]).unwrap();
        assert_eq!(p.global_threshold, 2.5);
        assert_eq!(p.caustic_threshold, 1.0);
        assert_eq!(p.cache.page_size, Some(8.0));
        assert_eq!(
            p.cache.budget_bytes(),
            10_000 * radphoton::gather::options::CACHED_PHOTON_BYTES
        );
        let (p, _) = parse(&["-aC", "64MB"]).unwrap();
        assert_eq!(p.cache.budget_bytes(), 64 << 20);
        assert!(parse(&["-aC", "x"]).is_err());
        assert!(parse(&["-apgb", "g", "80", "20"]).is_err());
        assert!(parse(&["-apg", "g", "0"]).is_err());
        assert!(parse(&["-apgt", "-1"]).is_err());
    }
}
