//! `mist`: a virtual material bounding a volume of participating medium (RADIANCE `m_mist`).
//! Its surfaces are invisible; a ray crossing one changes the medium it travels in. Inside,
//! the mist's extinction adds to the global `-me`, its albedo and eccentricity (when given)
//! replace the global `-ma` and `-mg`, and the light sources it names scatter into rays
//! (only named sources do: a mist without names changes only the medium). What the renderer
//! does with it lives in `render/medium.rs`; this file only parses.
//!
//! ```text
//! mod mist id
//! N src1 src2 .. srcN
//! 0
//! 0|3|6|7 [ rext gext bext [ ralb galb balb [ g ] ] ]
//! ```

use super::args::ArgCheck;
use super::color::Rgb;
use super::MaterialError;
use crate::scene::Primitive;

/// RADIANCE's limit on the sources one ray path scatters (`MAXSLIST`).
pub const MAX_SCATTER_SOURCES: usize = 32;

/// A parsed mist.
#[derive(Clone, Debug, PartialEq)]
pub struct Mist {
    /// Names of the light-source surfaces that scatter inside (relays `a>b` kept verbatim).
    pub sources: Vec<String>,
    /// Extinction per unit length added to the ray's medium (zero when not given).
    pub extinction: Rgb,
    /// Scattering albedo replacing the global one inside, when given.
    pub albedo: Option<Rgb>,
    /// Henyey-Greenstein eccentricity replacing the global one inside, when given.
    pub eccentricity: Option<f64>,
}

impl Mist {
    pub fn parse(prim: &Primitive) -> Result<Mist, MaterialError> {
        let check = ArgCheck::new(
            prim,
            "N source names, 0 ints, 0, 3, 6 or 7 reals (extinction, albedo, eccentricity)",
        );
        let names = check.strings(0, MAX_SCATTER_SOURCES)?;
        check.no_ints()?;
        let r = check.reals(&[0, 3, 6, 7])?;
        let extinction = if r.len() >= 3 {
            Rgb::new(r[0], r[1], r[2])
        } else {
            Rgb::BLACK
        };
        if r.iter().take(3).any(|&x| x < 0.0) {
            return Err(check.error("a negative extinction coefficient"));
        }
        Ok(Mist {
            sources: names.to_vec(),
            extinction,
            albedo: (r.len() >= 6).then(|| Rgb::new(r[3], r[4], r[5])),
            eccentricity: r.get(6).copied(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Args, Modifier, PrimType};

    fn mist(strings: &[&str], reals: &[f64]) -> Primitive {
        Primitive {
            modifier: Modifier::Void,
            kind: PrimType::Mist,
            name: "fog".into(),
            args: Args {
                strings: strings.iter().map(|s| s.to_string()).collect(),
                ints: Vec::new(),
                reals: reals.to_vec(),
            },
            pos: None,
        }
    }

    #[test]
    fn argument_forms() {
        let m = Mist::parse(&mist(&["bspot"], &[])).unwrap();
        assert_eq!(m.sources, vec!["bspot".to_string()]);
        assert_eq!(m.extinction, Rgb::BLACK);
        assert_eq!((m.albedo, m.eccentricity), (None, None));
        let m = Mist::parse(&mist(&[], &[0.1, 0.1, 0.4, 0.9, 0.9, 0.9, 0.3])).unwrap();
        assert_eq!(m.extinction, Rgb::new(0.1, 0.1, 0.4));
        assert_eq!(m.albedo, Some(Rgb::new(0.9, 0.9, 0.9)));
        assert_eq!(m.eccentricity, Some(0.3));
        let m = Mist::parse(&mist(&[], &[1.0, 2.0, 3.0])).unwrap();
        assert_eq!(m.albedo, None);
    }

    #[test]
    fn bad_arguments_are_errors() {
        assert!(Mist::parse(&mist(&[], &[1.0])).is_err());
        assert!(Mist::parse(&mist(&[], &[1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0])).is_err());
        assert!(Mist::parse(&mist(&[], &[-1.0, 0.0, 0.0])).is_err());
    }
}
