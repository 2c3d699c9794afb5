use super::*;
use proptest::prelude::*;

const FETCH: &str = "Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit";
const TRANSFER: &str = "Atlas:Grasp;Atlas:Navigate;Atlas:Deposit";

/// A plan written with `F` for a fetch and `T` for a transfer.
fn expand(short: &str) -> String {
    short
        .split(' ')
        .map(|s| match s {
            "F" => FETCH,
            "T" => TRANSFER,
            step => step,
        })
        .collect::<Vec<_>>()
        .join(";")
}

/// A small set of known intents, written for these tests, with plans by the fleet's conventions.
fn examples() -> Vec<Example> {
    let catalog = Catalog::skillchain_rtd();
    [
        (
            "Saw the beam to length and carry it to the yard.",
            "F Vulcan:Cut T",
        ),
        ("Glue these two boards together.", "F F Vulcan:Join"),
        ("Photograph the statue.", "F Iris:Photograph"),
        (
            "Coat the frame with paint, then weigh it.",
            "F Vulcan:Paint T Iris:Measure",
        ),
        ("Haul the crate from the dock to the shed.", "F"),
        (
            "Scan the label of the drum and measure its height.",
            "F Iris:ScanQR Iris:Measure",
        ),
    ]
    .into_iter()
    .map(|(intent, plan)| Example {
        intent: intent.into(),
        plan: parse_plan(&expand(plan), &catalog).unwrap(),
    })
    .collect()
}

fn rtd(intent: &str) -> Result<Retrieved, Refusal> {
    plan_intent(
        intent,
        &examples(),
        &Catalog::skillchain_rtd(),
        &Conditions::skillchain_rtd(),
    )
}

fn plan(intent: &str) -> String {
    match rtd(intent) {
        Ok(r) => r.plan.to_text(),
        Err(e) => panic!("{intent}: {e}"),
    }
}

#[test]
fn a_paraphrase_of_a_known_intent_gets_its_plan_unchanged() {
    let r = rtd("Please saw that beam to length and then carry it over to the yard").unwrap();
    assert_eq!(r.plan.to_text(), expand("F Vulcan:Cut T"));
    assert_eq!(
        r.nearest,
        "Saw the beam to length and carry it to the yard."
    );
    assert!(r.adaptations.is_empty(), "{:?}", r.adaptations);
    assert!(r.similarity >= MIN_SIMILARITY);
    // Words naming the same skill are one term: "bond" is "glue" is Vulcan:Join.
    assert_eq!(
        plan("Bond these two boards together."),
        expand("F F Vulcan:Join")
    );
}

#[test]
fn work_the_intent_names_takes_the_place_of_work_it_does_not() {
    let r = rtd("Trim the beam to length and carry it to the yard.").unwrap();
    assert_eq!(
        r.plan.to_text(),
        expand("F Vulcan:Cut T"),
        "a synonym, no change"
    );
    let r = rtd("Coat the frame with paint, then photograph it.").unwrap();
    assert_eq!(
        r.adaptations,
        vec![Adaptation::Replaced {
            from: Step::new("Iris", "Measure"),
            to: Step::new("Iris", "Photograph"),
        }]
    );
    assert_eq!(
        r.adaptations[0].to_string(),
        "Iris:Photograph in place of Iris:Measure"
    );
    // A skill of the other station: the logistics before it are planned again (the transfer to
    // Iris is not needed to cut at Vulcan, where the object already is).
    let r = rtd("Coat the frame with paint, then trim it.").unwrap();
    assert_eq!(r.nearest, "Coat the frame with paint, then weigh it.");
    assert_eq!(r.plan.to_text(), expand("F Vulcan:Paint Vulcan:Cut"));
}

#[test]
fn work_the_intent_does_not_name_is_dropped_and_work_with_no_place_refuses() {
    let r = rtd("Coat the frame with paint.").unwrap();
    assert_eq!(r.plan.to_text(), expand("F Vulcan:Paint"));
    assert_eq!(
        r.adaptations,
        vec![Adaptation::Dropped(Step::new("Iris", "Measure"))]
    );
    // Negated work is not named.
    assert_eq!(
        plan("Coat the frame with paint, but don't weigh it."),
        expand("F Vulcan:Paint")
    );
    // The nearest example scans and measures, and has no step for the photograph.
    match rtd("Photograph the drum, measure it and scan its label.") {
        Err(Refusal::UnplacedWork { nearest, skills }) => {
            assert_eq!(
                nearest,
                "Scan the label of the drum and measure its height."
            );
            assert_eq!(skills, "Iris:Photograph");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_number_word_sets_the_objects_and_a_carrying_verb_after_the_work_the_delivery() {
    let r = rtd("Glue these three boards together.").unwrap();
    assert_eq!(r.plan.to_text(), expand("F F F Vulcan:Join"));
    assert_eq!(r.adaptations, vec![Adaptation::Objects { from: 2, to: 3 }]);
    // The example counted two by its number word; without one, one object.
    assert_eq!(plan("Glue the board together."), expand("F Vulcan:Join"));
    // "three times" counts no objects.
    assert_eq!(
        plan("Glue the boards together three times."),
        expand("F Vulcan:Join")
    );
    assert_eq!(
        plan("Photograph the statue and move it to the hall."),
        expand("F Iris:Photograph T")
    );
    let r = rtd("Saw the beam to length.").unwrap();
    assert_eq!(r.plan.to_text(), expand("F Vulcan:Cut"));
    assert_eq!(r.adaptations, vec![Adaptation::Delivery { asked: false }]);
}

#[test]
fn text_near_no_example_is_refused_with_the_nearest_and_its_similarity() {
    for intent in [
        "What's the weather like?",
        "",
        "   ",
        "tell me a story about dragons",
    ] {
        match rtd(intent) {
            Err(Refusal::NotNear { similarity, .. }) => {
                assert!(similarity < MIN_SIMILARITY, "{intent}")
            }
            other => panic!("{intent}: {other:?}"),
        }
    }
    let message = rtd("What's the weather like?").unwrap_err().to_string();
    assert!(
        message.starts_with("no known intent is near enough"),
        "{message}"
    );
    assert_eq!(
        plan_intent(
            "Photograph the statue",
            &[],
            &Catalog::skillchain_rtd(),
            &Conditions::skillchain_rtd()
        ),
        Err(Refusal::NoExamples)
    );
    let long = "photograph ".repeat(MAX_WORDS + 1);
    assert_eq!(rtd(&long), Err(Refusal::TooLong));
}

#[test]
fn examples_in_any_order_give_the_same_answer() {
    let mut reversed = examples();
    reversed.reverse();
    let catalog = Catalog::skillchain_rtd();
    let conditions = Conditions::skillchain_rtd();
    for intent in [
        "Paint the beam",
        "Glue it",
        "Weigh the drum and photograph it",
        "statue",
    ] {
        assert_eq!(
            plan_intent(intent, &reversed, &catalog, &conditions),
            rtd(intent),
            "{intent}"
        );
    }
}

#[test]
fn an_adapted_plan_the_conditions_forbid_is_refused_with_the_checkers_reason() {
    let catalog = Catalog::skillchain_rtd();
    // Iris photographs only what Atlas holds: no logistics the example shows make that possible.
    let conditions = Conditions::from_json(
        r#"{"mobile":["Atlas"],"skills":{"Atlas:Navigate":{"effects":["moves"]},
            "Atlas:Grasp":{"requires":["handsFree","objectHere"],"effects":["picksUp"]},
            "Atlas:Deposit":{"requires":["holding"],"effects":["putsDown"]},
            "Iris:Photograph":{"requires":["holding"]}}}"#,
        &catalog,
    )
    .unwrap();
    match plan_intent("Photograph the statue", &examples(), &catalog, &conditions) {
        Err(e @ Refusal::Infeasible { .. }) => {
            assert!(e.to_string().contains("requires holding"), "{e}")
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn without_conditions_every_skill_is_work_and_only_named_work_stays() {
    let catalog = Catalog::skillchain_rtd();
    let r = plan_intent(
        "Photograph the statue",
        &examples(),
        &catalog,
        &Conditions::default(),
    );
    assert_eq!(r.unwrap().plan.to_text(), "Iris:Photograph");
}

proptest! {
    #[test]
    fn any_text_gets_a_valid_feasible_plan_or_a_refusal(
        text in "(?s).{0,200}",
        words in proptest::collection::vec(
            prop::sample::select(vec![
                "paint", "weld", "the", "two", "three", "and", "then", "carry", "to", "yard",
                "photograph", "don't", "weigh", "scan", "beam", "boards", "both", "halves",
                "deliver", "cut", "statue", "label", ",", ".", "glue", "haul", "crate",
            ]),
            0..30,
        ),
    ) {
        let catalog = Catalog::skillchain_rtd();
        let conditions = Conditions::skillchain_rtd();
        for intent in [text, words.join(" ")] {
            if let Ok(r) = plan_intent(&intent, &examples(), &catalog, &conditions) {
                prop_assert_eq!(parse_plan(&r.plan.to_text(), &catalog).unwrap(), r.plan.clone());
                prop_assert!(conditions.check(&r.plan).is_ok(), "{}: {}", intent, r.plan);
                prop_assert!(r.similarity >= MIN_SIMILARITY);
            }
        }
    }
}
