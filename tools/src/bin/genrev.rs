//! `genrev`: a surface of revolution about the z axis from a profile z(t), r(t).
//!
//! `genrev material name 'z(t)' 'r(t)' nseg [-e expr] [-f file] [-s]`
//!
//! t runs from 0 to 1 in `nseg` steps; each step becomes a cone (cup where z decreases),
//! a cylinder (tube) where r is constant, or a ring where z is constant. Where z
//! increases the surface faces outward, where it decreases inward. `-s` smooths the
//! shading with a `texfunc Phong` per segment (our `lib/rev.cal`) that blends the
//! neighbouring segments' normals. The expressions are in RADIANCE's function language
//! (`-e` and `-f` add definitions; `hermite`, `bezier`, `bspline` and `PI` are defined).
//! Output matches RADIANCE's genrev.

use anyhow::{anyhow, bail, Context, Result};
use radphoton::cfmt::format_g_width;
use radphoton::func::{ContextId, Env, EvalError, Evaluator, Handle, HostId, ProgramBuilder};
use radphoton_tools::genscene::command_header;
use radphoton_tools::report;

/// Changes in z or r below this do not count (RADIANCE's genrev FTINY).
const FTINY: f64 = 1e-9;

const USAGE: &str = "usage: genrev material name z(t) r(t) nseg [-e expr] [-f file] [-s]";

/// Curve bases genrev defines besides the built-in `hermite` (Bernstein cubic and the
/// uniform cubic B-spline).
const BASES: &str = "PI : 3.14159265358979323846;\n\
    bezier(p0, p1, p2, p3, x) : p0*(1+x*(-3+x*(3-x))) + p1*3*x*(1+x*(-2+x)) \
        + p2*3*x*x*(1-x) + p3*x*x*x;\n\
    bspline(p0, p1, p2, p3, x) : p0*(1/6+x*(-1/2+x*(1/2-1/6*x))) + p1*(2/3+x*x*(-1+1/2*x)) \
        + p2*(1/6+x*(1/2+x*(1/2-1/2*x))) + p3*(1/6*x*x*x);\n";

fn main() -> std::process::ExitCode {
    report::run("genrev", || {
        let args: Vec<String> = std::env::args().collect();
        print!("{}", generate(&args)?);
        Ok(())
    })
}

/// The profile's parameter as the host variable `t`.
struct At {
    t_id: HostId,
    t: f64,
}

impl Env for At {
    fn channel(&self, n: u32) -> Result<f64, EvalError> {
        Err(EvalError::Host(format!("${n}: genrev has no input fields")))
    }
    fn variable(&self, id: HostId) -> Result<f64, EvalError> {
        if id == self.t_id {
            Ok(self.t)
        } else {
            Err(EvalError::Host(format!(
                "host variable {} not supplied",
                id.0
            )))
        }
    }
}

struct Profile<'p> {
    ev: Evaluator<'p>,
    z: Handle,
    r: Handle,
    env: At,
}

impl Profile<'_> {
    fn at(&mut self, t: f64) -> Result<(f64, f64)> {
        self.env.t = t;
        self.ev.begin();
        let z = self.ev.value(&self.z, &self.env)?;
        let r = self.ev.value(&self.r, &self.env)?;
        if !(z.is_finite() && r.is_finite()) {
            bail!("the profile is not finite at t = {t} (z = {z}, r = {r})");
        }
        Ok((z, r))
    }
}

/// The unit normal (nz, nr) of the profile segment from (z0, r0) to (z1, r1).
fn normal(z0: f64, r0: f64, z1: f64, r1: f64) -> (f64, f64) {
    let (dz, dr) = (r0 - r1, z1 - z0);
    let len = (dr * dr + dz * dz).sqrt();
    (dz / len, dr / len)
}

/// Numbers as RADIANCE's current genrev prints them (`%18.12g`).
fn g18(v: f64) -> String {
    format_g_width(v, 18, 12)
}

/// The whole output for the command line `args` (program name first).
fn generate(args: &[String]) -> Result<String> {
    if args.len() < 6 {
        bail!("{USAGE}");
    }
    let mut b = ProgramBuilder::new();
    let t_id = b.host_variable("t");
    b.add_source("(genrev)", BASES, ContextId::GLOBAL)?;
    let mut smooth = false;
    let mut i = 6;
    while i < args.len() {
        match args[i].as_str() {
            "-e" if i + 1 < args.len() => {
                b.add_source("-e", &args[i + 1], ContextId::GLOBAL)?;
                i += 1;
            }
            "-f" if i + 1 < args.len() => {
                b.load_global(&args[i + 1])?;
                i += 1;
            }
            "-s" => smooth = true,
            other => bail!("unexpected argument \"{other}\"; {USAGE}"),
        }
        i += 1;
    }
    let nseg: i64 = args[5]
        .parse()
        .ok()
        .filter(|&n| n > 0)
        .ok_or_else(|| anyhow!("bad segment count \"{}\"; {USAGE}", args[5]))?;
    let prog = b.build()?;
    let z = prog
        .expression(&args[3], ContextId::GLOBAL, "z(t)")
        .context("z(t)")?;
    let r = prog
        .expression(&args[4], ContextId::GLOBAL, "r(t)")
        .context("r(t)")?;
    let mut p = Profile {
        ev: Evaluator::new(&prog),
        z,
        r,
        env: At { t_id, t: 0.0 },
    };
    let (material, name) = (&args[1], &args[2]);
    let surface_mod = if smooth { "Phong" } else { material.as_str() };
    let mut out = command_header(args);
    let n = nseg as f64;
    let (mut lastz, mut lastr) = p.at(0.0)?;
    let (mut z, mut r) = p.at(1.0 / n)?;
    let (mut lastnz, mut lastnr) = (0.0, 0.0);
    let (mut nz, mut nr) = normal(lastz, lastr, z, r);
    for seg in 1..=nseg {
        let (mut nextz, mut nextr, mut nextnz, mut nextnr) = (0.0, 0.0, 0.0, 0.0);
        if seg < nseg {
            (nextz, nextr) = p.at((seg + 1) as f64 / n)?;
            (nextnz, nextnr) = normal(z, r, nextz, nextr);
        }
        let down = z < lastz - FTINY;
        let up = !down && z > lastz + FTINY;
        let inward = r < lastr - FTINY;
        let outward = !inward && r > lastr + FTINY;
        if r < -FTINY || lastr < -FTINY {
            bail!("negative radius at segment {seg} (r = {})", r.min(lastr));
        }
        if up || down || inward || outward {
            if smooth {
                // The normal's z and r components as linear functions of z and r, from
                // the previous segment's normal to the next one's.
                out +=
                    &format!("\n{material} texfunc Phong\n4 rev_dx rev_dy rev_dz rev.cal\n0\n4\n");
                if up || down {
                    let s = (nextnz - lastnz) / (z - lastz);
                    out += &format!("\t{}\t{}\n", g18(s), g18(lastnz - s * lastz));
                } else {
                    out += &format!("\t0\t{}\n", if inward { 1 } else { -1 });
                }
                if inward || outward {
                    let s = (nextnr - lastnr) / (r - lastr);
                    out += &format!("\t{}\t{}\n", g18(s), g18(lastnr - s * lastr));
                } else {
                    out += &format!("\t0\t{}\n", if up { 1 } else { -1 });
                }
            }
            let id = format!("{name}.{seg}");
            if !(inward || outward) {
                let kind = if down { "tube" } else { "cylinder" };
                out += &format!(
                    "\n{surface_mod} {kind} {id}\n0\n0\n7\n\t0\t0\t{}\n\t0\t0\t{}\n\t{}\n",
                    g18(lastz),
                    g18(z),
                    g18(r)
                );
            } else if !(up || down) {
                out += &format!(
                    "\n{surface_mod} ring {id}\n0\n0\n8\n\t0\t0\t{}\n\t0\t0\t{}\n\t{}\t{}\n",
                    g18(z),
                    g18(if inward { 1.0 } else { -1.0 }),
                    g18(lastr),
                    g18(r)
                );
            } else {
                let kind = if down { "cup" } else { "cone" };
                out += &format!(
                    "\n{surface_mod} {kind} {id}\n0\n0\n8\n\t0\t0\t{}\n\t0\t0\t{}\n\t{}\t{}\n",
                    g18(lastz),
                    g18(z),
                    g18(lastr),
                    g18(r)
                );
            }
        }
        (lastz, lastr) = (z, r);
        (z, r) = (nextz, nextr);
        (lastnz, lastnr) = (nz, nr);
        (nz, nr) = (nextnz, nextnr);
    }
    Ok(out)
}
