//! Shared plumbing of the radphoton command-line programs: RADIANCE-style option parsing
//! ([`options`]) and the one error-reporting path every tool goes through ([`report`]).

pub mod bench;
pub mod genscene;
pub mod options;
pub mod perez;
pub mod photon_options;
pub mod progress_bar;
pub mod render_defaults;
pub mod render_options;
pub mod render_setup;
pub mod report;
pub mod skytime;
pub mod sun;
