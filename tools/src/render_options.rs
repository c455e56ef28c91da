//! The rendering options `rpict` and `rtrace` share, mapped onto the engine's
//! [`RenderParams`]. Each program handles its own options first (views, output formats) and
//! hands the rest here.

use crate::options::{bool_option, ArgCursor};
use anyhow::{bail, Context, Result};
use radphoton::render::RenderParams;

/// Applies one rendering option to `params`. Returns `Ok(false)` when `option` is not a
/// rendering option (so the caller can report it as unknown).
pub fn apply(option: &str, args: &mut ArgCursor, params: &mut RenderParams) -> Result<bool> {
    let p = params;
    match option {
        "-dt" => p.direct.threshold = args.value(option)?,
        "-dc" => p.direct.certainty = args.value(option)?,
        "-dj" => p.direct.jitter = args.value(option)?,
        "-ds" => p.direct.sampling = args.value(option)?,
        "-dr" => p.direct.relays = args.value(option)?,
        "-dp" => p.direct.pretest_density = args.value(option)?,
        "-ab" => p.ambient.bounces = args.value(option)?,
        "-ad" => p.ambient.divisions = args.value(option)?,
        "-as" => p.ambient.super_samples = args.value(option)?,
        // -aa 0 turns the irradiance cache off (Monte Carlo ambient sampling); negative
        // values count as 0, as RADIANCE's do.
        "-aa" => p.ambient.accuracy = args.value::<f64>(option)?.max(0.0),
        "-ar" => p.ambient.resolution = args.value(option)?,
        "-af" => p.ambient.cache_file = Some(args.word(option)?.into()),
        "-aF" => bail!(
            "-aF: ambient value files shared between processes are not supported \
             (use -af FILE, or one process with -n threads)"
        ),
        "-av" => p.ambient.value = args.reals::<3>(option)?,
        "-aw" => p.ambient.value_weight = args.value(option)?,
        "-ae" => p.ambient.exclude.push(args.word(option)?),
        "-ai" => p.ambient.include.push(args.word(option)?),
        "-aE" => p
            .ambient
            .exclude
            .extend(modifier_file(&args.word(option)?)?),
        "-aI" => p
            .ambient
            .include
            .extend(modifier_file(&args.word(option)?)?),
        "-me" => p.medium.extinction = args.reals::<3>(option)?,
        "-ma" => p.medium.albedo = args.reals::<3>(option)?,
        "-mg" => p.medium.eccentricity = args.value(option)?,
        "-ms" => p.medium.sampling_distance = args.value(option)?,
        "-ss" => p.specular_sampling = args.value(option)?,
        "-st" => p.specular_threshold = args.value(option)?,
        "-lr" => p.limit_reflections = args.value(option)?,
        "-lw" => p.limit_weight = args.value(option)?,
        "-am" => p.photon_max_radius = args.value(option)?,
        "-n" => {
            let n: usize = args.value(option)?;
            if n == 0 {
                bail!("-n 0: need at least one thread");
            }
            p.threads = n;
        }
        "-t" => p.report_interval = args.value(option)?,
        o if crate::photon_options::apply(o, args, &mut p.photon)? => {}
        _ => {
            if let Some(v) = bool_option(option, "dv", p.direct.visibility) {
                p.direct.visibility = v;
            } else if let Some(v) = bool_option(option, "bv", p.backface_visible) {
                p.backface_visible = v;
            } else if let Some(v) = bool_option(option, "i", p.irradiance) {
                p.irradiance = v;
            } else if let Some(v) = bool_option(option, "u", p.uncorrelated) {
                p.uncorrelated = v;
            } else if let Some(v) = bool_option(option, "w", p.warnings) {
                p.warnings = v;
            } else {
                return Ok(false);
            }
        }
    }
    Ok(true)
}

/// Reads modifier names from a file (whitespace separated), as `-aE`/`-aI` take.
fn modifier_file(path: &str) -> Result<Vec<String>> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read modifier file {path}"))?;
    Ok(text.split_whitespace().map(String::from).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(words: &[&str], mut params: RenderParams) -> Result<RenderParams> {
        let mut args = ArgCursor::new(words.iter().map(|s| s.to_string()).collect())?;
        while let Some(opt) = args.next_option() {
            if !apply(&opt, &mut args, &mut params)? {
                bail!("unknown option {opt}");
            }
        }
        Ok(params)
    }

    #[test]
    fn options_set_fields() {
        let p = parse(
            &[
                "-ab", "2", "-ad", "64", "-av", ".1", ".2", ".3", "-bv-", "-i", "-lr", "-8",
            ],
            RenderParams::rpict_defaults(),
        )
        .unwrap();
        assert_eq!(p.ambient.bounces, 2);
        assert_eq!(p.ambient.divisions, 64);
        assert_eq!(p.ambient.value, [0.1, 0.2, 0.3]);
        assert!(!p.backface_visible);
        assert!(p.irradiance);
        assert_eq!(p.limit_reflections, -8);
    }

    #[test]
    fn irradiance_cache_options() {
        let p = parse(
            &["-aa", "0.15", "-ar", "32", "-af", "amb.cache", "-aw", "4"],
            RenderParams::rpict_defaults(),
        )
        .unwrap();
        assert_eq!(p.ambient.accuracy, 0.15);
        assert_eq!(p.ambient.resolution, 32);
        assert_eq!(p.ambient.value_weight, 4);
        assert_eq!(
            p.ambient.cache_file.as_deref(),
            Some(std::path::Path::new("amb.cache"))
        );
        let p = parse(&["-aa", "-1"], RenderParams::rpict_defaults()).unwrap();
        assert_eq!(p.ambient.accuracy, 0.0);
        let e = parse(&["-aF", "x"], RenderParams::rpict_defaults()).unwrap_err();
        assert!(e.to_string().contains("not supported"), "{e}");
        let e = parse(&["-ab", "x"], RenderParams::rpict_defaults()).unwrap_err();
        assert!(e.to_string().contains("-ab"), "{e}");
    }

    #[test]
    fn unknown_options_are_left_to_the_caller() {
        let e = parse(&["-zz"], RenderParams::rpict_defaults()).unwrap_err();
        assert_eq!(e.to_string(), "unknown option -zz");
    }
}
