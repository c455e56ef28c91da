//! What a rerun unit may take over from its failed first attempt: the records whose
//! computation did not depend on the cache.
//!
//! A speculative unit that fails validation is rerun from the start (see `wave`), and
//! most of its cost is the records it made: a hemisphere of hundreds of rays each. When
//! a record's sample rays cannot reach the cache (the last cached level, see
//! `Tracer::samples_are_independent`), its value, record and the random numbers it used
//! are a function of where it stands, the ray's state and the random stream at its start
//! ([`MadeKey`]). So the first attempt keeps each such record under that key ([`Made`]),
//! and the rerun, arriving at the same lookup with the same key (each pixel or input ray
//! starts a stream of its own, so a rerun traces the same rays with the same numbers
//! until some lookup sees a record the first attempt could not), takes the record, its
//! value, its ray count and the stream's state after it instead of tracing the
//! hemisphere again. Same bits, less work.

use super::record::Record;
use crate::material::Rgb;
use crate::sampling::SampleRng;
use glam::DVec3;

/// Where and with what a record was computed: with the scene and the options,
/// everything its computation reads.
#[derive(Clone, Debug, PartialEq)]
pub struct MadeKey {
    pub position: DVec3,
    pub normal: DVec3,
    pub ambient_depth: i32,
    pub level: i32,
    pub weight: f64,
    /// The stream as the computation found it.
    pub rng: SampleRng,
}

/// A computed ambient value kept for a rerun.
#[derive(Clone, Debug)]
pub struct Made {
    pub key: MadeKey,
    /// The value returned (`None`: every sample was cut).
    pub value: Option<Rgb>,
    /// The record stored, if one was.
    pub record: Option<Record>,
    /// The stream as the computation left it.
    pub rng_after: SampleRng,
    /// Rays it traced.
    pub rays: u64,
}

/// Takes the entry kept for `key` out of `kept`, if there is one.
pub(super) fn take(kept: &mut Vec<Made>, key: &MadeKey) -> Option<Made> {
    let i = kept.iter().position(|m| m.key == *key)?;
    #[cfg(test)]
    TAKEN.with(|t| t.set(t.get() + 1));
    Some(kept.swap_remove(i))
}

#[cfg(test)]
thread_local! {
    /// Entries taken on this thread (tests check that a rerun did replay).
    pub(crate) static TAKEN: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn key(x: f64, seed: u64) -> MadeKey {
        MadeKey {
            position: DVec3::new(x, 0.0, 0.0),
            normal: DVec3::Z,
            ambient_depth: 0,
            level: 0,
            weight: 1.0,
            rng: SampleRng::seed_from_u64(seed),
        }
    }

    fn made(k: MadeKey) -> Made {
        Made {
            rng_after: k.rng.clone(),
            key: k,
            value: Some(Rgb::gray(0.5)),
            record: None,
            rays: 7,
        }
    }

    #[test]
    fn only_the_exact_key_is_taken_and_only_once() {
        let mut kept = vec![made(key(1.0, 1)), made(key(2.0, 1))];
        assert!(take(&mut kept, &key(1.0, 2)).is_none(), "another stream");
        assert!(take(&mut kept, &key(1.5, 1)).is_none(), "another point");
        let got = take(&mut kept, &key(2.0, 1)).expect("kept");
        assert_eq!(got.key, key(2.0, 1));
        assert!(take(&mut kept, &key(2.0, 1)).is_none(), "taken once");
        assert_eq!(kept.len(), 1);
    }
}
