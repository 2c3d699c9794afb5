//! The sweeps "beyond the paper": how often the oracle commits exactly the right plan when some
//! providers collude or err on their own, as benign noise grows, and whether a ROVER-style
//! synthesised plan ([`skillchain_synthesis`]) beats selecting one provider's plan.
//!
//! Everything here is pure and seeded: a [`Fleet`] of simulated providers answers the benchmark's
//! tasks one round after another, each similarity method keeps its own reputations across the
//! rounds as the oracle does, and [`run`] counts the rounds each method got right. The `sweeps`
//! binary runs the grids of [`sweep`], [`report`] turns the counts into tables and findings and
//! [`plots`] into charts; [`feasibility`] reports what the feasibility check changes.

pub mod feasibility;
pub mod lag;
pub mod plots;
pub mod report;
pub mod sweep;

pub use sweep::{run, Attack, Fleet, RunResult};
