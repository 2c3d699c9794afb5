use super::*;
use proptest::prelude::*;
use skillchain_plan::{Effect, Fact, RobotType, Skill, SkillConditions};

const FETCH: &str = "Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit";
const TRANSFER: &str = "Atlas:Grasp;Atlas:Navigate;Atlas:Deposit";

/// `text` (`fetch` and `transfer` stand for the paper's two moves) in words over the paper's
/// fleet, the objects called `names`.
fn paper(text: &str, names: &[&str]) -> String {
    let text = text.replace("fetch", FETCH).replace("transfer", TRANSFER);
    plan_text_in_words(
        &text,
        &Catalog::skillchain_rtd(),
        &Conditions::skillchain_rtd(),
        names,
    )
    .unwrap()
}

#[test]
fn the_issues_example_reads_as_the_issue_says_it() {
    assert_eq!(
        paper("fetch;Vulcan:Cut;transfer;Iris:Photograph", &["the casing"]),
        "Atlas brings the casing to Vulcan; Vulcan cuts it; Atlas carries it to Iris; Iris photographs it"
    );
    assert_eq!(
        paper("fetch;Vulcan:Cut;transfer;Iris:Photograph", &[]),
        "Atlas brings the object to Vulcan; Vulcan cuts it; Atlas carries it to Iris; Iris photographs it"
    );
}

#[test]
fn work_at_one_station_is_a_clause_per_step_and_a_delivery_carries_it_away() {
    assert_eq!(
        paper("fetch;Iris:ScanQR;Iris:Measure;transfer", &[]),
        "Atlas brings the object to Iris; Iris scans its QR; Iris measures it; Atlas carries it away"
    );
    assert_eq!(
        paper("fetch;Vulcan:Join;Vulcan:Paint;transfer;Iris:Photograph", &[]),
        "Atlas brings the object to Vulcan; Vulcan joins it; Vulcan paints it; Atlas carries it to Iris; Iris photographs it"
    );
}

#[test]
fn two_fetches_before_the_work_are_two_objects_then_them() {
    assert_eq!(
        paper("fetch;fetch;Vulcan:Join;transfer", &[]),
        "Atlas brings the first object to Vulcan; Atlas brings the second object to Vulcan; Vulcan joins them; Atlas carries them away"
    );
    assert_eq!(
        paper("fetch;fetch;Iris:Photograph", &["the wooden gear", "the copper valve"]),
        "Atlas brings the wooden gear to Iris; Atlas brings the copper valve to Iris; Iris photographs them"
    );
    assert_eq!(
        paper("fetch;fetch;Vulcan:Paint", &["the bracket"]),
        "Atlas brings the bracket to Vulcan; Atlas brings the second object to Vulcan; Vulcan paints them"
    );
}

#[test]
fn a_plan_that_starts_or_ends_unlike_the_papers_says_only_what_it_does() {
    assert_eq!(paper("Vulcan:Cut", &[]), "Vulcan cuts the object");
    assert_eq!(
        paper("Iris:ScanQR", &["the parcel"]),
        "Iris scans the QR of the parcel"
    );
    assert_eq!(
        paper("fetch", &[]),
        "Atlas fetches the object and delivers it"
    );
    assert_eq!(
        paper("transfer;Iris:Measure", &[]),
        "Atlas carries the object to Iris; Iris measures it"
    );
    assert_eq!(
        paper("Atlas:Navigate;Atlas:Grasp;Atlas:Navigate", &[]),
        "Atlas fetches the object and moves with it"
    );
    assert_eq!(paper("Atlas:Navigate", &[]), "Atlas moves");
}

#[test]
fn a_catalog_without_conditions_is_said_a_step_at_a_time() {
    let words = plan_text_in_words(
        "Atlas:Navigate;atlas:grasp;Iris:Photograph",
        &Catalog::skillchain_rtd(),
        &Conditions::default(),
        &["the casing"],
    );
    assert_eq!(
        words.unwrap(),
        "Atlas navigates; Atlas grasps; Iris photographs"
    );
}

#[test]
fn robots_and_skills_the_catalog_lacks_are_said_by_their_names() {
    let words = plan_text_in_words(
        "Ghost:Haunt;Vulcan:QualityCheck;Iris:Photograph",
        &Catalog::skillchain_rtd(),
        &Conditions::skillchain_rtd(),
        &[],
    );
    assert_eq!(
        words.unwrap(),
        "Ghost haunts; Vulcan performs QualityCheck; Iris photographs the object"
    );
    assert_eq!(
        plan_text_in_words(
            "Atlas:Grasp;;Photograph",
            &Catalog::skillchain_rtd(),
            &Conditions::default(),
            &[]
        ),
        Err(WordsError::NotAStep {
            position: 2,
            text: "Photograph".into()
        })
    );
    assert_eq!(
        plan_in_words(&[], &Catalog::skillchain_rtd(), &Conditions::default(), &[]),
        "no steps"
    );
}

#[test]
fn another_fleet_reads_by_its_own_conditions() {
    let catalog = Catalog::from_json(
        r#"{"robotTypes":[{"name":"Courier","skills":[{"name":"Pickup"},{"name":"Drive"},{"name":"Dropoff"}]},
            {"name":"Drone","skills":[{"name":"Fly"},{"name":"Photograph"},{"name":"Charge"}]},
            {"name":"Hub","skills":[{"name":"Sort"},{"name":"Inspection"}]}]}"#,
    )
    .unwrap();
    let conditions = Conditions::from_json(
        r#"{"mobile":["Courier","Drone"],"skills":{
            "Courier:Pickup":{"requires":["handsFree","objectHere"],"effects":["picksUp"]},
            "Courier:Drive":{"effects":["moves"]},
            "Courier:Dropoff":{"requires":["holding"],"effects":["putsDown"]},
            "Drone:Fly":{"effects":["moves"]},
            "Drone:Charge":{"requires":["at:Hub"]},
            "Hub:Sort":{"requires":["objectHere"]},
            "Hub:Inspection":{"requires":["objectHere"]}}}"#,
        &catalog,
    )
    .unwrap();
    let words = plan_text_in_words(
        "Courier:Drive;Courier:Pickup;Courier:Drive;Courier:Dropoff;Hub:Sort;Hub:Inspection;Drone:Fly;Drone:Charge;Drone:Photograph",
        &catalog,
        &conditions,
        &["the parcel"],
    );
    assert_eq!(
        words.unwrap(),
        "Courier brings the parcel to Hub; Hub sorts it; Hub performs Inspection on it; Drone moves; Drone charges; Drone photographs"
    );
}

/// A catalog of 1 to 4 robot types with 1 to 4 skills each, names of any valid shape, and
/// conditions with any effects in any order (mobile or not).
fn any_fleet() -> impl Strategy<Value = (Catalog, Conditions)> {
    let skill = (
        "[A-Za-z][A-Za-z0-9_-]{0,9}",
        prop::collection::vec(
            prop_oneof![
                Just(Effect::Moves),
                Just(Effect::PicksUp),
                Just(Effect::PutsDown)
            ],
            0..4,
        ),
        any::<bool>(),
    );
    let robot = (
        "[A-Za-z][A-Za-z0-9_-]{0,7}",
        prop::collection::vec(skill, 1..5),
        any::<bool>(),
    );
    prop::collection::vec(robot, 1..5).prop_map(|robots| {
        let mut catalog = Catalog {
            robot_types: Vec::new(),
            max_plan_steps: None,
        };
        let mut conditions = Conditions::default();
        for (r, (name, skills, mobile)) in robots.into_iter().enumerate() {
            // The index keeps names unique, as a valid catalog's are.
            let name = format!("{name}{r}");
            if mobile {
                conditions.mobile.push(name.clone());
            }
            let mut robot = RobotType {
                name: name.clone(),
                role: String::new(),
                skills: Vec::new(),
                instances: Vec::new(),
            };
            for (s, (skill, effects, on_object)) in skills.into_iter().enumerate() {
                let skill = format!("{skill}{s}");
                let requires = if on_object {
                    vec![Fact::ObjectHere]
                } else {
                    Vec::new()
                };
                conditions.skills.insert(
                    format!("{name}:{skill}"),
                    SkillConditions { requires, effects },
                );
                robot.skills.push(Skill {
                    name: skill,
                    parameter: String::new(),
                    description: String::new(),
                    phrases: Vec::new(),
                });
            }
            catalog.robot_types.push(robot);
        }
        catalog.validate().expect("a valid catalog");
        (catalog, conditions)
    })
}

/// A fleet and a plan of 1 to 30 of its steps.
fn any_plan() -> impl Strategy<Value = (Catalog, Conditions, Vec<Step>)> {
    any_fleet().prop_flat_map(|(catalog, conditions)| {
        let steps = catalog.steps();
        let plan = prop::collection::vec(prop::sample::select(steps), 1..30);
        (Just(catalog), Just(conditions), plan)
    })
}

fn dedup(names: impl IntoIterator<Item = String>) -> Vec<String> {
    let mut names: Vec<String> = names.into_iter().collect();
    names.dedup();
    names
}

/// The robot each clause is about: its first word.
fn subjects(words: &str) -> Vec<String> {
    words
        .split("; ")
        .map(|clause| clause.split(' ').next().unwrap_or_default().to_string())
        .collect()
}

proptest! {
    /// Any plan of any valid catalog is said, a clause per piece and one per work step, about
    /// the plan's robots in its order.
    #[test]
    fn every_valid_plan_is_said_a_clause_per_work_step_in_the_plans_order(
        (catalog, conditions, steps) in any_plan(),
        named in any::<bool>(),
    ) {
        let names: &[&str] = if named { &["the casing"] } else { &[] };
        let words = plan_in_words(&steps, &catalog, &conditions, names);
        let pieces = pieces::pieces(&steps, &conditions);
        let work: Vec<String> = pieces
            .iter()
            .filter_map(|p| match p {
                Piece::Work { step, .. } => Some(step.robot.clone()),
                Piece::Leg(_) => None,
            })
            .collect();
        let without_effects = steps
            .iter()
            .filter(|s| conditions.skills[&s.to_string()].effects.is_empty())
            .count();
        prop_assert_eq!(work.len(), without_effects);
        prop_assert_eq!(words.split("; ").count(), pieces.len(), "{}", words);
        let robots = pieces.iter().map(|p| match p {
            Piece::Work { step, .. } => step.robot.clone(),
            Piece::Leg(leg) => leg.robot.clone(),
        });
        prop_assert_eq!(subjects(&words), robots.collect::<Vec<_>>());
        prop_assert_eq!(
            dedup(subjects(&words)),
            dedup(steps.iter().map(|s| s.robot.clone()))
        );
        prop_assert_eq!(&words, &plan_in_words(&steps, &catalog, &conditions, names));
    }

    /// Over the paper's fleet every plan of its steps is said with Vulcan's and Iris's steps a
    /// clause each, and every move of Atlas a clause of Atlas.
    #[test]
    fn every_plan_of_the_papers_fleet_has_a_clause_per_station_step(
        steps in prop::collection::vec(prop::sample::select(Catalog::skillchain_rtd().steps()), 1..30)
    ) {
        let words = plan_in_words(
            &steps,
            &Catalog::skillchain_rtd(),
            &Conditions::skillchain_rtd(),
            &[],
        );
        let stations = |robots: Vec<String>| -> Vec<String> {
            robots.into_iter().filter(|r| r != "Atlas").collect()
        };
        prop_assert_eq!(
            stations(subjects(&words)),
            stations(steps.iter().map(|s| s.robot.clone()).collect())
        );
        prop_assert!(!words.contains("performs"), "{}", words);
    }
}
