//! Photon estimates for the renderer (`rpict`/`rtrace` with photon maps): the maps a render
//! opened, density estimates over their nearest photons, bias compensation, and the
//! statistics `-t` reports.
//!
//! * [`density`]: the disc density estimate over the k nearest photons.
//! * [`bias`]: bias compensation (`-apgb`, `-apcb`, `-ap file min max`, `mkpmap -appb`):
//!   the bandwidth chosen per estimate between a minimum and a maximum.
//! * [`volume`]: the volume density estimate (in-scattering from `-apv` volume photons).

pub mod bias;
pub mod density;
pub mod volume;
