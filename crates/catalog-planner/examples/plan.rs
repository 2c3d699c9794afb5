//! Plans each argument with the paper's catalog and prints the answer (`F` fetch, `T` transfer):
//! `cargo run -p skillchain-catalog-planner --example plan -- "Cut the rod, then photograph it"`.
use skillchain_catalog_planner::plan_intent;
use skillchain_plan::{Catalog, Conditions};

fn main() {
    let (catalog, conditions) = (Catalog::skillchain_rtd(), Conditions::skillchain_rtd());
    for intent in std::env::args().skip(1) {
        let answer = plan_intent(&intent, &catalog, &conditions).map(|p| {
            p.to_text()
                .replace(
                    "Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit",
                    "F",
                )
                .replace("Atlas:Grasp;Atlas:Navigate;Atlas:Deposit", "T")
        });
        match answer {
            Ok(plan) => println!("{intent:?}\n  {plan}"),
            Err(e) => println!("{intent:?}\n  NO PLAN: {e}"),
        }
    }
}
