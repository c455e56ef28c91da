//! Virtual receivers (`mkpmap -aps mod`, `-apS modfile`): surfaces of an `antimatter`
//! modifier that store the photons entering them from the front and let every photon pass
//! on unscattered, so they change no light transport and only collect photons.
//!
//! They exist for sensor points off real geometry (a workplane grid read with `rtrace -I`):
//! a photon estimate there otherwise gathers photons from the nearest parallel surface (the
//! floor below), counts them over a disc reaching that far, and comes out low. The photons
//! a receiver stores go to the map their path selects, as on any diffuse surface: the
//! direct map before the first bounce, the global (and caustic) maps after it. Rendering
//! treats the receiver as the antimatter it is: rays pass through it.
//!
//! As RADIANCE (`getPhotonSensors` in pmapmat.c), naming a modifier that is not antimatter,
//! or none that exists, is an error.

use crate::material::Material;
use crate::scene::ObjIndex;
use crate::world::{MaterialEntry, TableId, World};
use std::collections::HashSet;

/// Why the receivers named on the command line cannot be used.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ReceiverError {
    #[error(
        "photon receiver modifier {0} is not antimatter (-aps/-apS need antimatter modifiers)"
    )]
    NotAntimatter(String),
    #[error("no photon receiver found: no antimatter modifier named {}", .0.join(", "))]
    NotFound(Vec<String>),
}

/// The antimatter modifiers that act as receivers, by table and index.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Receivers {
    modifiers: HashSet<(TableId, ObjIndex)>,
}

impl Receivers {
    /// Finds the modifiers `names` name in every table of the world (the top scene, the
    /// instanced scenes, the meshes' own modifiers). Empty `names`: no receivers.
    pub fn resolve(world: &World, names: &[String]) -> Result<Receivers, ReceiverError> {
        let mut found = Receivers::default();
        if names.is_empty() {
            return Ok(found);
        }
        let mut error = None;
        world.for_each_material(&mut |table, index, material| {
            let name = world.name_in(table, index);
            if !names.iter().any(|n| n == name) {
                return;
            }
            if !matches!(material, Material::Antimatter(_)) {
                error.get_or_insert_with(|| ReceiverError::NotAntimatter(name.to_string()));
                return;
            }
            found.modifiers.insert((table, index));
        });
        if let Some(e) = error {
            return Err(e);
        }
        if found.modifiers.is_empty() {
            return Err(ReceiverError::NotFound(names.to_vec()));
        }
        Ok(found)
    }

    pub fn is_empty(&self) -> bool {
        self.modifiers.is_empty()
    }

    /// Number of receiver modifiers found.
    pub fn len(&self) -> usize {
        self.modifiers.len()
    }

    /// Whether a photon hitting a surface of `entry` is stored there: `entry` is a receiver
    /// and the photon enters it (arrives on its front).
    pub fn receives(&self, entry: &MaterialEntry<'_>, front: bool) -> bool {
        front && !self.modifiers.is_empty() && self.modifiers.contains(&(entry.table, entry.index))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::Antimatter;

    #[test]
    fn only_front_hits_on_listed_modifiers_are_received() {
        let m = Material::Antimatter(Antimatter {
            modifiers: Vec::new(),
            shader: None,
            unknown: Vec::new(),
        });
        let mut r = Receivers::default();
        assert!(r.is_empty());
        r.modifiers.insert((TableId::Scene(0), 3));
        let e = MaterialEntry {
            material: &m,
            table: TableId::Scene(0),
            index: 3,
        };
        assert!(r.receives(&e, true));
        // Leaving the antimatter (a back hit) stores nothing.
        assert!(!r.receives(&e, false));
        // Another modifier, or the same index in another table, is not a receiver.
        assert!(!r.receives(&MaterialEntry { index: 4, ..e }, true));
        let elsewhere = MaterialEntry {
            table: TableId::Scene(1),
            ..e
        };
        assert!(!r.receives(&elsewhere, true));
        assert_eq!(r.len(), 1);
    }
}
