//! Any bytes, as an LLM answer: parsing must never panic, and a plan it accepts must print to a
//! canonical text that parses back to the same plan.
#![no_main]

use libfuzzer_sys::fuzz_target;
use skillchain_plan::{parse_plan, Catalog};
use std::sync::OnceLock;

static CATALOG: OnceLock<Catalog> = OnceLock::new();

fuzz_target!(|data: &[u8]| {
    let catalog = CATALOG.get_or_init(Catalog::skillchain_rtd);
    let text = String::from_utf8_lossy(data);
    if let Ok(plan) = parse_plan(&text, catalog) {
        let again = parse_plan(&plan.to_text(), catalog).expect("canonical text parses");
        assert_eq!(again, plan);
    }
});
