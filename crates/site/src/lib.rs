//! The site map of a catalog (its optional `"siteMap"` section): where the fleet works, as VDA
//! 5050 nodes, which vehicle each robot instance is, and how each skill executes, so that a plan
//! (which names no places) can be run by vehicles that take orders of nodes with actions.
//!
//! - **nodes**: ids with positions (metres, radians) on one map; `pickup` (where the object lies
//!   at the start), `delivery` (where it goes when a plan carries it to no station), one station
//!   node per robot type that is not mobile, and a `home` per mobile vehicle;
//! - **vehicles**: per robot instance its VDA 5050 `manufacturer` and `serialNumber` (its MQTT
//!   topics are `uagv/v2/<manufacturer>/<serialNumber>/…`), and for a mobile one its home node;
//! - **skills**: per `Robot:Skill` the node action it is (`actionType`, `actionParameters`); a
//!   skill without one (Atlas's Navigate) is an order to drive to a node and nothing else.
//!
//! [`SiteMap::ground`] puts every step of a plan at a node from the feasibility check's witness
//! ([`Conditions::witness`]): a step at a station happens at that station's node; a step of a
//! mobile robot that the witness leaves *elsewhere* happens where the object physically is
//! (`pickup` until it is first carried off; where it was put down after) when the step picks it
//! up or the robot's next step does, at `delivery` when the robot carries the object there, and
//! at the robot's home otherwise; any other step happens where its robot already is.

use serde::{Deserialize, Serialize};
use skillchain_plan::{Catalog, Conditions, Effect, Infeasible, Step};
use std::collections::BTreeMap;
use thiserror::Error;

/// A place vehicles go to, as a VDA 5050 node.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
pub struct SiteNode {
    pub id: String,
    pub x: f64,
    pub y: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theta: Option<f64>,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
}

/// The VDA 5050 vehicle that one robot instance is.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
pub struct Vehicle {
    pub manufacturer: String,
    pub serial_number: String,
    /// Where a mobile vehicle starts and returns to (a node id); none for a station robot.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub home: Option<String>,
}

/// How a skill executes: the node action of its step (none: the order only drives).
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
pub struct SkillAction {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub action_type: Option<String>,
    /// VDA 5050 action parameters, key → value.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub action_parameters: BTreeMap<String, serde_json::Value>,
}

/// The `"siteMap"` section of a catalog file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase", deny_unknown_fields)]
pub struct SiteMap {
    pub map_id: String,
    pub nodes: Vec<SiteNode>,
    pub pickup: String,
    pub delivery: String,
    /// Robot type (not mobile) → its station's node id.
    pub stations: BTreeMap<String, String>,
    /// Robot instance id → its vehicle.
    pub vehicles: BTreeMap<String, Vehicle>,
    /// `Robot:Skill` → how it executes.
    pub skills: BTreeMap<String, SkillAction>,
}

#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum SiteMapError {
    #[error("the site map is not valid JSON: {0}")]
    Json(String),
    #[error("site map: node {0:?} is listed twice")]
    DuplicateNode(String),
    #[error("site map: {what} names node {node:?}, which is not in its nodes")]
    UnknownNode { what: String, node: String },
    #[error("site map: station robot type {0:?} has no station node (add it to \"stations\")")]
    NoStation(String),
    #[error("site map: {0:?} in \"stations\" is not a robot type of the catalog that stands at a station")]
    NotAStation(String),
    #[error("site map: robot instance {0:?} has no vehicle (add it to \"vehicles\")")]
    NoVehicle(String),
    #[error("site map: vehicle {0:?} is not a robot instance of the catalog")]
    UnknownVehicle(String),
    #[error("site map: mobile vehicle {0:?} has no home node")]
    NoHome(String),
    #[error("site map: vehicles {first:?} and {second:?} share manufacturer and serial number; each needs its own topics")]
    SharedTopic { first: String, second: String },
    #[error(
        "site map: {what} {value:?} is not a valid MQTT topic level (use A-Z a-z 0-9 _ . : -)"
    )]
    BadTopicLevel { what: String, value: String },
    #[error("site map: {0:?} in \"skills\" is not a Robot:Skill of the catalog")]
    UnknownSkill(String),
    #[error("site map: skill {0} of a station robot has no actionType; it would do nothing")]
    NoAction(String),
}

/// Where a step happens.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Target {
    /// At this node.
    Node(String),
    /// At the home of whichever vehicle of the type runs the step.
    Home,
}

#[derive(Deserialize)]
struct CatalogFileSite {
    #[serde(default, rename = "siteMap")]
    site_map: Option<SiteMap>,
}

/// VDA 5050 (and the vda-5050-lib) restricts topic levels to these characters.
fn valid_topic_level(text: &str) -> bool {
    !text.is_empty()
        && text
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "_.:-".contains(c))
}

impl SiteMap {
    /// The site map of a catalog file, if it has one, checked against the catalog and its
    /// conditions (which robot types are mobile).
    pub fn from_catalog_json(
        text: &str,
        catalog: &Catalog,
        conditions: &Conditions,
    ) -> Result<Option<SiteMap>, SiteMapError> {
        let file: CatalogFileSite =
            serde_json::from_str(text).map_err(|e| SiteMapError::Json(e.to_string()))?;
        file.site_map
            .map(|site| site.validated(catalog, conditions).map(|()| site))
            .transpose()
    }

    /// The node with this id.
    pub fn node(&self, id: &str) -> Option<&SiteNode> {
        self.nodes.iter().find(|n| n.id == id)
    }

    /// How `Robot:Skill` executes (none: it only drives).
    pub fn action(&self, step: &Step) -> Option<&SkillAction> {
        self.skills
            .get(&step.to_string())
            .filter(|a| a.action_type.is_some())
    }

    /// Every name the map uses refers to a node, a robot type, an instance or a skill of the
    /// catalog, each instance is a vehicle with its own topics, each station robot type has a
    /// station, and each of their skills an action.
    pub fn validated(
        &self,
        catalog: &Catalog,
        conditions: &Conditions,
    ) -> Result<(), SiteMapError> {
        for (i, node) in self.nodes.iter().enumerate() {
            if self.nodes[..i].iter().any(|n| n.id == node.id) {
                return Err(SiteMapError::DuplicateNode(node.id.clone()));
            }
        }
        let known = |what: String, node: &str| match self.node(node) {
            Some(_) => Ok(()),
            None => Err(SiteMapError::UnknownNode {
                what,
                node: node.to_string(),
            }),
        };
        known("pickup".into(), &self.pickup)?;
        known("delivery".into(), &self.delivery)?;
        let mobile = |name: &str| conditions.mobile.iter().any(|m| m == name);
        for (robot, node) in &self.stations {
            match catalog.robot(robot) {
                Some(r) if !mobile(&r.name) => known(format!("the station of {robot}"), node)?,
                _ => return Err(SiteMapError::NotAStation(robot.clone())),
            }
        }
        for robot in &catalog.robot_types {
            let is_mobile = mobile(&robot.name);
            if !is_mobile && !self.stations.contains_key(&robot.name) {
                return Err(SiteMapError::NoStation(robot.name.clone()));
            }
            for instance in &robot.instances {
                let vehicle = self
                    .vehicles
                    .get(instance)
                    .ok_or_else(|| SiteMapError::NoVehicle(instance.clone()))?;
                match (&vehicle.home, is_mobile) {
                    (Some(home), _) => known(format!("the home of {instance}"), home)?,
                    (None, true) => return Err(SiteMapError::NoHome(instance.clone())),
                    (None, false) => {}
                }
            }
            if !is_mobile {
                for skill in &robot.skills {
                    let step = Step::new(robot.name.clone(), skill.name.clone());
                    if self.action(&step).is_none() {
                        return Err(SiteMapError::NoAction(step.to_string()));
                    }
                }
            }
        }
        let instances: Vec<&String> = catalog
            .robot_types
            .iter()
            .flat_map(|r| &r.instances)
            .collect();
        for (id, vehicle) in &self.vehicles {
            if !instances.contains(&id) {
                return Err(SiteMapError::UnknownVehicle(id.clone()));
            }
            for (what, value) in [
                ("manufacturer", &vehicle.manufacturer),
                ("serialNumber", &vehicle.serial_number),
            ] {
                if !valid_topic_level(value) {
                    return Err(SiteMapError::BadTopicLevel {
                        what: format!("the {what} of {id}"),
                        value: value.clone(),
                    });
                }
            }
            let same = |v: &Vehicle| {
                v.manufacturer == vehicle.manufacturer && v.serial_number == vehicle.serial_number
            };
            if let Some((first, _)) = self
                .vehicles
                .iter()
                .take_while(|(o, _)| *o != id)
                .find(|(_, v)| same(v))
            {
                return Err(SiteMapError::SharedTopic {
                    first: first.clone(),
                    second: id.clone(),
                });
            }
        }
        for key in self.skills.keys() {
            let known_skill = key.split_once(':').is_some_and(|(robot, skill)| {
                catalog.robot(robot).is_some_and(|r| {
                    r.name == robot && r.skill(skill).is_some_and(|s| s.name == skill)
                })
            });
            if !known_skill {
                return Err(SiteMapError::UnknownSkill(key.clone()));
            }
        }
        Ok(())
    }

    /// Where each step of a feasible plan happens (module docs), from the conditions' witness.
    pub fn ground(
        &self,
        steps: &[Step],
        conditions: &Conditions,
    ) -> Result<Vec<Target>, Infeasible> {
        let witness = conditions.witness(steps)?;
        // Where the object physically lies (None: held), and where each mobile robot type is.
        let mut object: Option<Target> = Some(Target::Node(self.pickup.clone()));
        let mut robots: BTreeMap<&str, Target> = BTreeMap::new();
        let mut targets = Vec::with_capacity(steps.len());
        for (i, (step, placed)) in steps.iter().zip(&witness).enumerate() {
            let effects = effects_of(conditions, step);
            let station = placed
                .station
                .as_ref()
                .and_then(|s| self.stations.get(s))
                .map(|node| Target::Node(node.clone()));
            let picks = effects.contains(&Effect::PicksUp);
            let next_picks = || {
                steps[i + 1..]
                    .iter()
                    .find(|s| s.robot == step.robot)
                    .is_some_and(|s| effects_of(conditions, s).contains(&Effect::PicksUp))
            };
            let target = match station {
                Some(at_station) => at_station,
                None if !conditions.mobile.contains(&step.robot) => Target::Home,
                None if picks => object.clone().unwrap_or(Target::Home),
                None if effects.contains(&Effect::Moves) => {
                    if placed.holding {
                        Target::Node(self.delivery.clone())
                    } else if next_picks() {
                        object.clone().unwrap_or(Target::Home)
                    } else {
                        Target::Home
                    }
                }
                None => robots
                    .get(step.robot.as_str())
                    .cloned()
                    .unwrap_or(Target::Home),
            };
            if conditions.mobile.contains(&step.robot) {
                robots.insert(step.robot.as_str(), target.clone());
            }
            for effect in &effects {
                match effect {
                    Effect::PicksUp => object = None,
                    Effect::PutsDown => object = Some(target.clone()),
                    Effect::Moves => {}
                }
            }
            targets.push(target);
        }
        Ok(targets)
    }
}

/// What a step changes, by its skill's conditions.
fn effects_of(conditions: &Conditions, step: &Step) -> Vec<Effect> {
    conditions
        .skills
        .get(&step.to_string())
        .map(|c| c.effects.clone())
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;
    use skillchain_plan::catalog::SKILLCHAIN_RTD_CATALOG_JSON;
    use skillchain_plan::parse_plan;

    fn rtd() -> (Catalog, Conditions, SiteMap) {
        let catalog = Catalog::skillchain_rtd();
        let conditions = Conditions::skillchain_rtd();
        let site = SiteMap::from_catalog_json(SKILLCHAIN_RTD_CATALOG_JSON, &catalog, &conditions)
            .unwrap()
            .expect("the default catalog has a site map");
        (catalog, conditions, site)
    }

    fn ground(plan: &str) -> Vec<String> {
        let (catalog, conditions, site) = rtd();
        let plan = parse_plan(plan, &catalog).unwrap();
        site.ground(plan.steps(), &conditions)
            .unwrap()
            .into_iter()
            .map(|t| match t {
                Target::Node(n) => n,
                Target::Home => "home".into(),
            })
            .collect()
    }

    #[test]
    fn the_default_catalog_maps_every_instance_station_and_skill() {
        let (catalog, _, site) = rtd();
        for robot in &catalog.robot_types {
            for instance in &robot.instances {
                assert!(site.vehicles.contains_key(instance), "{instance}");
            }
        }
        let grasp = site.action(&Step::new("Atlas", "Grasp")).unwrap();
        assert_eq!(grasp.action_type.as_deref(), Some("pick"));
        let deposit = site.action(&Step::new("Atlas", "Deposit")).unwrap();
        assert_eq!(deposit.action_type.as_deref(), Some("drop"));
        assert_eq!(site.action(&Step::new("Atlas", "Navigate")), None);
        let join = site.action(&Step::new("Vulcan", "Join")).unwrap();
        assert_eq!(join.action_type.as_deref(), Some("Join"));
        // A catalog without a site map still loads, and has none.
        let bare = r#"{"robotTypes":[{"name":"A","skills":[{"name":"S"}]}]}"#;
        let bare_catalog = Catalog::from_json(bare).unwrap();
        assert_eq!(
            SiteMap::from_catalog_json(bare, &bare_catalog, &Conditions::default()),
            Ok(None)
        );
    }

    #[test]
    fn every_navigate_goes_where_the_conditions_send_it() {
        // Fetch the object, weld it at Vulcan, photograph it at Iris, deliver it.
        assert_eq!(
            ground(
                "Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Vulcan:Join;\
                 Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Iris:Photograph;\
                 Atlas:Grasp;Atlas:Navigate;Atlas:Deposit"
            ),
            [
                "pickup",
                "pickup",
                "vulcan-station",
                "vulcan-station",
                "vulcan-station",
                "vulcan-station",
                "iris-station",
                "iris-station",
                "iris-station",
                "iris-station",
                "delivery",
                "delivery",
            ]
        );
        // A Navigate that picks nothing up next and carries nothing goes home.
        assert_eq!(
            ground("Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Iris:ScanQR;Atlas:Navigate"),
            ["pickup", "pickup", "iris-station", "iris-station", "iris-station", "home"]
        );
        // Grasp with no Navigate before it happens where the object lies.
        assert_eq!(
            ground("Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Vulcan:Cut"),
            [
                "pickup",
                "vulcan-station",
                "vulcan-station",
                "vulcan-station"
            ]
        );
    }

    #[test]
    fn an_infeasible_plan_is_not_grounded() {
        let (catalog, conditions, site) = rtd();
        let plan = parse_plan("Vulcan:Join", &catalog).unwrap();
        let e = site.ground(plan.steps(), &conditions).unwrap_err();
        assert_eq!(e.position, Some(1));
    }

    #[test]
    fn a_bad_site_map_says_what_to_fix() {
        let (catalog, conditions, site) = rtd();
        let mut missing = site.clone();
        missing.vehicles.remove("atlas-2");
        assert_eq!(
            missing.validated(&catalog, &conditions),
            Err(SiteMapError::NoVehicle("atlas-2".into()))
        );
        let mut shared = site.clone();
        let first = shared.vehicles["atlas-1"].clone();
        shared.vehicles.insert("atlas-2".into(), first);
        assert!(matches!(
            shared.validated(&catalog, &conditions),
            Err(SiteMapError::SharedTopic { .. })
        ));
        let mut lost = site.clone();
        lost.stations.insert("Iris".into(), "nowhere".into());
        assert!(lost
            .validated(&catalog, &conditions)
            .unwrap_err()
            .to_string()
            .contains("\"nowhere\""));
        let mut idle = site.clone();
        idle.skills.remove("Iris:Measure");
        assert_eq!(
            idle.validated(&catalog, &conditions),
            Err(SiteMapError::NoAction("Iris:Measure".into()))
        );
        let mut topic = site;
        topic.vehicles.get_mut("iris-1").unwrap().serial_number = "iris/1".into();
        assert!(matches!(
            topic.validated(&catalog, &conditions),
            Err(SiteMapError::BadTopicLevel { .. })
        ));
    }
}
