//! The consensus core of SkillChain: what the oracle and every endorsing peer must compute
//! alike. The skill catalog, plans and their parsing, plan similarity, reputation-weighted
//! consensus and the reputation update of the paper, and the feasibility check of a plan
//! against the conditions its catalog declares for its skills. The chaincode links this and
//! nothing else of the plan domain: what makes plans rather than checks them lives beside it
//! (`skillchain-catalog-planner`, `skillchain-synthesis`), as does what grounds them at places
//! (`skillchain-site`) and the benchmark's tasks (`skillchain-rtd`).
//!
//! Everything here is deterministic and free of I/O, so that the oracle daemon and every
//! endorsing peer (inside the chaincode) reach bit-identical results. Values that peers must agree
//! on are integers: similarities are [`Hundredths`], reputations are exact rationals
//! ([`Reputation`]), and comparisons between weighted scores are exact cross-multiplications.
//! Floats appear only in the order-agnostic baselines (TF-IDF), which are rounded to hundredths
//! before anything is compared, exactly like the paper's scripts.

pub mod catalog;
pub mod consensus;
pub mod feasibility;
pub mod fixed;
pub mod plan;
pub mod reputation;
pub mod similarity;

pub use catalog::{Catalog, CatalogError, RobotType, Skill, DEFAULT_MAX_PLAN_STEPS};
pub use consensus::{
    aggregate, aggregate_feasible, Answer, ProviderScore, RoundOutcome, Selection,
};
pub use feasibility::{
    parse_answer, AnswerError, Conditions, ConditionsError, Effect, Fact, Infeasible, Placement,
    SkillConditions,
};
pub use fixed::Hundredths;
pub use plan::{parse_plan, steps_text, Plan, PlanError, Step, MAX_PLAN_STEPS};
pub use reputation::Reputation;
pub use similarity::{Exact, Lcs, Similarity, SimilarityMatrix, TfIdf};
