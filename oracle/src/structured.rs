//! Structured answers: what a provider with `structured = "…"` adds to its chat-completion
//! request so that the server can only generate a plan over the catalog, and how its answer is
//! read back into plan text. Pure functions of the catalog; no I/O.
//!
//! Invariants (tested below, with a property test over random catalogs):
//! - the *steps* are exactly the catalog's `Robot:Skill` pairs, each once, in catalog order and
//!   catalog spelling ([`catalog_steps`]);
//! - the JSON schema ([`json_schema`]) admits exactly the objects `{"steps": [s1, …, sn]}` with
//!   every `si` one of those steps and `1 <= n <= max`, and nothing else (no other key, no other
//!   string, no other type);
//! - the GBNF grammar ([`gbnf`]) admits exactly the texts `s1;s2;…;sn` with every `si` one of
//!   those steps and `1 <= n <= max`, and nothing else (no whitespace, no trailing `;`);
//! - `max` is the catalog's [`Catalog::max_plan_steps`] (never above [`MAX_PLAN_STEPS`]), the
//!   limit `parse_plan` applies, so every admitted answer is a valid plan of the catalog
//!   (feasibility, the conditions, is still checked as for any answer);
//! - [`Structured::read_answer`] turns `{"steps": [s1, …, sn]}` into `s1;…;sn`, whose steps are
//!   the array's elements one for one; an answer of another shape is *not a plan*, and the
//!   error says why. A grammar answer is already plan text and is passed on unchanged.
//!
//! What each server expects (checked against the servers' sources):
//! - `json_schema`: OpenAI's `response_format: {"type": "json_schema", "json_schema": {"name",
//!   "strict": true, "schema"}}`: OpenAI, OpenRouter, vLLM and llama.cpp's own `llama-server`.
//! - `json_object`: `response_format: {"type": "json_object", "schema": …}`: the form
//!   llama-cpp-python's server takes (its `response_format.type` is only `"text"` or
//!   `"json_object"`, so it refuses `"json_schema"` with HTTP 422); `llama-server` takes it too.
//! - `grammar`: a top-level `grammar` field with GBNF text: llama-cpp-python's server and
//!   `llama-server` (the `{m,n}` repetition needs a llama.cpp from 2024 or later).

use serde::Deserialize;
use serde_json::{json, Map, Value};
use skillchain_plan::{Catalog, MAX_PLAN_STEPS};

/// How a provider's answers are constrained (`structured` in the provider's config).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Structured {
    /// OpenAI's `response_format` of type `json_schema`.
    JsonSchema,
    /// `response_format` of type `json_object` with a `schema` (llama-cpp-python's server).
    JsonObject,
    /// A llama.cpp GBNF `grammar`.
    Grammar,
}

/// The values `structured` may take, for error messages.
pub const ALLOWED: &str = "\"json_schema\", \"json_object\" or \"grammar\"";

/// The name the JSON schema is sent under (OpenAI requires one).
pub const SCHEMA_NAME: &str = "skillchain_plan";

/// Why a structured answer is not a plan.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("the structured answer is not a plan: {0}")]
pub struct NotAPlan(pub String);

impl Structured {
    pub fn label(self) -> &'static str {
        match self {
            Structured::JsonSchema => "json_schema",
            Structured::JsonObject => "json_object",
            Structured::Grammar => "grammar",
        }
    }

    /// The fields to add to the chat-completion request body.
    pub fn request_fields(self, catalog: &Catalog) -> Map<String, Value> {
        let mut fields = Map::new();
        match self {
            Structured::JsonSchema => {
                fields.insert(
                    "response_format".into(),
                    json!({
                        "type": "json_schema",
                        "json_schema": {
                            "name": SCHEMA_NAME,
                            "strict": true,
                            "schema": json_schema(catalog),
                        },
                    }),
                );
            }
            Structured::JsonObject => {
                fields.insert(
                    "response_format".into(),
                    json!({"type": "json_object", "schema": json_schema(catalog)}),
                );
            }
            Structured::Grammar => {
                fields.insert("grammar".into(), Value::String(gbnf(catalog)));
            }
        }
        fields
    }

    /// The plan text of an answer: the steps of `{"steps": […]}` joined by `;` for the JSON
    /// modes, the answer itself for `grammar`.
    pub fn read_answer(self, content: &str) -> Result<String, NotAPlan> {
        match self {
            Structured::JsonSchema | Structured::JsonObject => read_steps_json(content),
            Structured::Grammar => Ok(content.to_string()),
        }
    }
}

/// The most steps an admitted answer has: the limit `parse_plan` applies.
pub fn max_steps(catalog: &Catalog) -> usize {
    catalog.max_plan_steps().min(MAX_PLAN_STEPS)
}

/// Every `Robot:Skill` step of the catalog, in catalog order and spelling.
pub fn catalog_steps(catalog: &Catalog) -> Vec<String> {
    catalog.steps().iter().map(ToString::to_string).collect()
}

/// The JSON schema of an answer: `{"steps": [one of the catalog's steps, …]}`, 1 to
/// [`max_steps`] of them, no other key.
pub fn json_schema(catalog: &Catalog) -> Value {
    json!({
        "type": "object",
        "properties": {
            "steps": {
                "type": "array",
                "items": {"type": "string", "enum": catalog_steps(catalog)},
                "minItems": 1,
                "maxItems": max_steps(catalog),
            },
        },
        "required": ["steps"],
        "additionalProperties": false,
    })
}

/// A GBNF string literal.
fn gbnf_literal(text: &str) -> String {
    let mut out = String::from("\"");
    for c in text.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// The llama.cpp GBNF grammar of an answer: 1 to [`max_steps`] of the catalog's steps joined
/// by `;`, nothing before, between or after them.
pub fn gbnf(catalog: &Catalog) -> String {
    let max = max_steps(catalog);
    let alternatives: Vec<String> = catalog_steps(catalog)
        .iter()
        .map(|s| gbnf_literal(s))
        .collect();
    let root = if max > 1 {
        format!("root ::= step (\";\" step){{0,{}}}\n", max - 1)
    } else {
        "root ::= step\n".to_string()
    };
    format!("{root}step ::= {}\n", alternatives.join(" | "))
}

/// Longest piece of an answer quoted back in an error.
const QUOTE_CHARS: usize = 80;

fn quote(text: &str) -> String {
    match text.char_indices().nth(QUOTE_CHARS) {
        Some((cut, _)) => format!("{:?}…", &text[..cut]),
        None => format!("{text:?}"),
    }
}

/// `{"steps": ["A:B", …]}` → `A:B;…`. Whether each step is in the catalog is for `parse_plan`
/// to say (its errors name the step); here only the shape is checked, and no element may hold a
/// separator (`;` or a line break), so that the plan's steps are the array's elements.
fn read_steps_json(content: &str) -> Result<String, NotAPlan> {
    let value: Value = serde_json::from_str(content.trim()).map_err(|e| {
        NotAPlan(format!(
            "it is not JSON ({e}); it begins {}",
            quote(content.trim())
        ))
    })?;
    let Value::Object(object) = value else {
        return Err(NotAPlan(format!(
            "it is JSON but not an object with \"steps\": {}",
            quote(content.trim())
        )));
    };
    if let Some(other) = object.keys().find(|k| k.as_str() != "steps") {
        return Err(NotAPlan(format!(
            "the object has a key {other:?}; only \"steps\" is allowed"
        )));
    }
    let Some(steps) = object.get("steps") else {
        return Err(NotAPlan("the object has no \"steps\"".into()));
    };
    let Value::Array(steps) = steps else {
        return Err(NotAPlan(format!(
            "\"steps\" is not an array of strings but {}",
            quote(&steps.to_string())
        )));
    };
    let mut texts = Vec::with_capacity(steps.len());
    for (i, step) in steps.iter().enumerate() {
        let Value::String(text) = step else {
            return Err(NotAPlan(format!(
                "step {} is not a string but {}",
                i + 1,
                quote(&step.to_string())
            )));
        };
        if text.contains([';', '\n', '\r']) {
            return Err(NotAPlan(format!(
                "step {} {} holds more than one step",
                i + 1,
                quote(text)
            )));
        }
        texts.push(text.as_str());
    }
    Ok(texts.join(";"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use skillchain_plan::{parse_plan, RobotType, Skill};

    fn rtd() -> Catalog {
        Catalog::skillchain_rtd()
    }

    /// The GBNF of [`gbnf`] read back: its step literals and its repetition bound. Fails the
    /// test on any other shape, so that a change of format is noticed here.
    fn grammar_parts(grammar: &str) -> (Vec<String>, usize) {
        let mut lines = grammar.lines();
        let root = lines.next().expect("a root rule");
        let step = lines.next().expect("a step rule");
        assert_eq!(lines.next(), None, "only two rules: {grammar}");
        let max = if root == "root ::= step" {
            1
        } else {
            let bound = root
                .strip_prefix("root ::= step (\";\" step){0,")
                .and_then(|r| r.strip_suffix('}'))
                .unwrap_or_else(|| panic!("unexpected root rule {root:?}"));
            bound.parse::<usize>().unwrap() + 1
        };
        let alternatives = step
            .strip_prefix("step ::= ")
            .expect("step rule")
            .split(" | ")
            .map(|lit| {
                let inner = lit
                    .strip_prefix('"')
                    .and_then(|l| l.strip_suffix('"'))
                    .unwrap_or_else(|| panic!("not a literal: {lit:?}"));
                assert!(!inner.contains(['"', '\\']), "an escape in {inner:?}");
                inner.to_string()
            })
            .collect();
        (alternatives, max)
    }

    /// Whether the grammar admits `text`: 1..=max of its literals joined by ';'.
    fn grammar_admits(grammar: &str, text: &str) -> bool {
        let (alternatives, max) = grammar_parts(grammar);
        let parts: Vec<&str> = text.split(';').collect();
        parts.len() <= max && parts.iter().all(|p| alternatives.iter().any(|a| a == p))
    }

    /// Whether a value is admitted by [`json_schema`]'s schema (the keywords it uses only).
    fn schema_admits(schema: &Value, value: &Value) -> bool {
        let steps_schema = &schema["properties"]["steps"];
        let allowed: Vec<&str> = steps_schema["items"]["enum"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_str().unwrap())
            .collect();
        let (min, max) = (
            steps_schema["minItems"].as_u64().unwrap() as usize,
            steps_schema["maxItems"].as_u64().unwrap() as usize,
        );
        assert_eq!(schema["additionalProperties"], false);
        assert_eq!(schema["required"], json!(["steps"]));
        let Some(object) = value.as_object() else {
            return false;
        };
        let Some(steps) = object.get("steps").and_then(Value::as_array) else {
            return false;
        };
        object.len() == 1
            && (min..=max).contains(&steps.len())
            && steps
                .iter()
                .all(|s| s.as_str().is_some_and(|s| allowed.contains(&s)))
    }

    #[test]
    fn the_steps_are_the_catalogs_own() {
        let steps = catalog_steps(&rtd());
        assert_eq!(
            steps,
            [
                "Atlas:Navigate",
                "Atlas:Grasp",
                "Atlas:Deposit",
                "Vulcan:Join",
                "Vulcan:Cut",
                "Vulcan:Paint",
                "Iris:ScanQR",
                "Iris:Measure",
                "Iris:Photograph"
            ]
        );
        for s in &steps {
            assert_eq!(parse_plan(s, &rtd()).unwrap().to_text(), *s);
        }
    }

    #[test]
    fn the_json_schema_is_an_enum_of_the_steps_up_to_the_plan_limit() {
        let mut catalog = rtd();
        catalog.max_plan_steps = Some(20);
        let schema = json_schema(&catalog);
        assert_eq!(
            schema["properties"]["steps"]["items"]["enum"],
            json!(catalog_steps(&catalog))
        );
        assert_eq!(schema["properties"]["steps"]["maxItems"], 20);
        assert_eq!(schema["properties"]["steps"]["minItems"], 1);
        assert!(schema_admits(
            &schema,
            &json!({"steps": ["Atlas:Navigate", "Vulcan:Cut"]})
        ));
        assert!(!schema_admits(&schema, &json!({"steps": []})));
        assert!(!schema_admits(&schema, &json!({"steps": ["Atlas:Fly"]})));
        assert!(!schema_admits(
            &schema,
            &json!({"steps": ["Atlas:Navigate"], "note": "hi"})
        ));
        assert!(!schema_admits(
            &schema,
            &json!({"steps": vec!["Atlas:Navigate"; 21]})
        ));
    }

    #[test]
    fn the_request_fields_of_each_mode() {
        let catalog = rtd();
        let f = Structured::JsonSchema.request_fields(&catalog);
        assert_eq!(f.len(), 1);
        assert_eq!(f["response_format"]["type"], "json_schema");
        assert_eq!(f["response_format"]["json_schema"]["name"], SCHEMA_NAME);
        assert_eq!(f["response_format"]["json_schema"]["strict"], true);
        assert_eq!(
            f["response_format"]["json_schema"]["schema"],
            json_schema(&catalog)
        );
        let f = Structured::JsonObject.request_fields(&catalog);
        assert_eq!(
            Value::Object(f),
            json!({"response_format": {"type": "json_object", "schema": json_schema(&catalog)}})
        );
        let f = Structured::Grammar.request_fields(&catalog);
        assert_eq!(Value::Object(f), json!({"grammar": gbnf(&catalog)}));
    }

    #[test]
    fn the_grammar_of_the_papers_fleet() {
        let grammar = gbnf(&rtd());
        assert!(
            grammar.starts_with("root ::= step (\";\" step){0,63}\nstep ::= \"Atlas:Navigate\" | "),
            "{grammar}"
        );
        assert!(grammar_admits(&grammar, "Atlas:Navigate;Vulcan:Cut"));
        assert!(!grammar_admits(&grammar, "Atlas:Navigate;"));
        assert!(!grammar_admits(&grammar, "Atlas:Navigate; Vulcan:Cut"));
        assert!(!grammar_admits(&grammar, ""));
        let mut one = rtd();
        one.max_plan_steps = Some(1);
        assert_eq!(grammar_parts(&gbnf(&one)).1, 1);
        assert!(gbnf(&one).starts_with("root ::= step\n"));
    }

    #[test]
    fn a_literal_escapes_what_gbnf_would_read_as_syntax() {
        assert_eq!(gbnf_literal("A:B"), "\"A:B\"");
        assert_eq!(gbnf_literal("a\"b\\c\nd"), "\"a\\\"b\\\\c\\nd\"");
    }

    #[test]
    fn a_json_answer_becomes_plan_text() {
        let read = |s: &str| Structured::JsonSchema.read_answer(s);
        assert_eq!(
            read(r#"{"steps":["Atlas:Navigate","Atlas:Grasp"]}"#).unwrap(),
            "Atlas:Navigate;Atlas:Grasp"
        );
        assert_eq!(
            read(" \n{ \"steps\" : [ \"Vulcan:Cut\" ] }\n").unwrap(),
            "Vulcan:Cut"
        );
        // The shape is right: whether the steps are a plan is parse_plan's to say.
        let text = read(r#"{"steps":["Atlas:Fly"]}"#).unwrap();
        assert!(parse_plan(&text, &rtd())
            .unwrap_err()
            .to_string()
            .contains("no skill \"Fly\""));
        assert_eq!(read(r#"{"steps":[]}"#).unwrap(), "");
        assert_eq!(
            Structured::JsonObject.read_answer(r#"{"steps":["Iris:ScanQR"]}"#),
            Ok("Iris:ScanQR".into())
        );
    }

    #[test]
    fn a_json_answer_that_is_not_a_plan_says_why() {
        let why = |s: &str| Structured::JsonSchema.read_answer(s).unwrap_err().0;
        assert!(why("Sure, I can do that.").starts_with("it is not JSON"));
        assert!(why(r#"{"steps":["Atlas:Navigate","Atl"#).starts_with("it is not JSON"));
        assert!(why("[\"Atlas:Navigate\"]").contains("not an object"));
        assert!(why("{}").contains("no \"steps\""));
        assert!(why(r#"{"steps":"Atlas:Navigate"}"#).contains("not an array"));
        assert!(why(r#"{"steps":["Atlas:Navigate",3]}"#).contains("step 2 is not a string"));
        assert!(why(r#"{"steps":["Atlas:Navigate;Atlas:Grasp"]}"#).contains("more than one"));
        assert!(why(r#"{"plan":"x","steps":[]}"#).contains("key \"plan\""));
        let long = format!("{{\"steps\": [\"{}", "x".repeat(500));
        assert!(why(&long).len() < 250, "{}", why(&long));
        assert!(NotAPlan("x".into())
            .to_string()
            .starts_with("the structured answer is not a plan"));
    }

    #[test]
    fn a_grammar_answer_is_passed_on_unchanged() {
        for s in ["Atlas:Navigate;Vulcan:Cut", "anything", ""] {
            assert_eq!(Structured::Grammar.read_answer(s).unwrap(), s);
        }
    }

    #[test]
    fn the_mode_is_read_from_its_config_name() {
        #[derive(Deserialize)]
        struct C {
            structured: Structured,
        }
        for (text, mode) in [
            ("json_schema", Structured::JsonSchema),
            ("json_object", Structured::JsonObject),
            ("grammar", Structured::Grammar),
        ] {
            let c: C = toml::from_str(&format!("structured = {text:?}")).unwrap();
            assert_eq!(c.structured, mode);
            assert_eq!(mode.label(), text);
            assert!(ALLOWED.contains(&format!("{text:?}")));
        }
        assert!(toml::from_str::<C>("structured = \"gbnf\"").is_err());
    }

    fn name() -> impl Strategy<Value = String> {
        "[A-Za-z][A-Za-z0-9_-]{0,6}"
    }

    /// A valid catalog of 1–4 robot types with 1–4 skills each and a plan limit of 1–12.
    fn catalog() -> impl Strategy<Value = Catalog> {
        (
            prop::collection::btree_map(name(), prop::collection::btree_set(name(), 1..5), 1..5),
            1usize..13,
        )
            .prop_map(|(types, max)| Catalog {
                robot_types: types
                    .into_iter()
                    .map(|(robot, skills)| RobotType {
                        name: robot,
                        role: String::new(),
                        skills: skills
                            .into_iter()
                            .map(|s| Skill {
                                name: s,
                                parameter: String::new(),
                                description: String::new(),
                                phrases: Vec::new(),
                            })
                            .collect(),
                        instances: Vec::new(),
                    })
                    .collect(),
                max_plan_steps: Some(max),
            })
            .prop_filter("a valid catalog", |c| c.validate().is_ok())
    }

    proptest! {
        /// Over random catalogs and random texts built from steps and near-misses: the grammar
        /// admits a text exactly when it is a canonical plan of the catalog (catalog spelling,
        /// `;` only, at most the plan limit), and the schema admits `{"steps": …}` exactly when
        /// its elements are such steps; what the reader makes of an admitted JSON answer is
        /// that same plan.
        #[test]
        fn schema_and_grammar_admit_exactly_the_catalogs_plans(
            catalog in catalog(),
            picks in prop::collection::vec((any::<prop::sample::Index>(), 0u8..8), 0..16),
        ) {
            let steps = catalog_steps(&catalog);
            let mut distinct = steps.clone();
            distinct.sort();
            distinct.dedup();
            prop_assert_eq!(distinct.len(), steps.len());
            let expected: usize = catalog.robot_types.iter().map(|r| r.skills.len()).sum();
            prop_assert_eq!(steps.len(), expected);

            // Mostly real steps; sometimes a near-miss (case, space, unknown skill, separator).
            let chosen: Vec<String> = picks
                .iter()
                .map(|(i, twist)| {
                    let s = i.get(&steps).clone();
                    match twist {
                        0 => s.to_lowercase(),
                        1 => format!(" {s}"),
                        2 => format!("{s}x"),
                        3 => s.replace(':', "::"),
                        _ => s,
                    }
                })
                .collect();
            let text = chosen.join(";");
            let canonical = parse_plan(&text, &catalog)
                .map(|p| p.to_text() == text)
                .unwrap_or(false);
            let grammar = gbnf(&catalog);
            let (alternatives, max) = grammar_parts(&grammar);
            prop_assert_eq!(&alternatives, &steps);
            prop_assert_eq!(max, catalog.max_plan_steps());
            prop_assert_eq!(grammar_admits(&grammar, &text), canonical, "text {:?}", text);

            let schema = json_schema(&catalog);
            let answer = json!({"steps": chosen});
            prop_assert_eq!(schema_admits(&schema, &answer), canonical);
            if canonical {
                let read = Structured::JsonSchema.read_answer(&answer.to_string()).unwrap();
                prop_assert_eq!(parse_plan(&read, &catalog).unwrap().to_text(), text);
            }
        }
    }
}
