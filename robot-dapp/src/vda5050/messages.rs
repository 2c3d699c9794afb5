//! VDA 5050 2.0 messages as serde types: what SkillChain publishes (`order`, `instantActions`),
//! in full as the 2.0 JSON schemas require them, and what it reads from a vehicle (`state`,
//! `connection`, `factsheet`), only the fields it acts on, every other field ignored.
//!
//! What a vehicle sends is untrusted: [`hear`] takes a raw MQTT message and returns a message of
//! this vehicle, or why it is ignored (another topic, too large, not the JSON of its topic, another
//! vehicle's header); nothing it ignores can reach the ledger.

use serde::{Deserialize, Serialize};
use skillchain_api::time::Timestamp;
use std::time::SystemTime;

/// The protocol version SkillChain speaks (topics `uagv/v2/…`).
pub const VERSION: &str = "2.0.0";
/// Largest vehicle message read; a real state is a few KiB.
pub const MAX_MESSAGE_BYTES: usize = 64 * 1024;

/// A vehicle, as its topics name it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct VehicleId {
    pub manufacturer: String,
    pub serial_number: String,
}

impl VehicleId {
    /// `uagv/v2/<manufacturer>/<serialNumber>/<topic>`.
    pub fn topic(&self, topic: &str) -> String {
        format!(
            "uagv/v2/{}/{}/{topic}",
            self.manufacturer, self.serial_number
        )
    }
}

/// The header every message carries.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Header {
    pub header_id: u32,
    pub timestamp: String,
    pub version: String,
    pub manufacturer: String,
    pub serial_number: String,
}

impl Header {
    pub fn new(vehicle: &VehicleId, header_id: u32) -> Self {
        Header {
            header_id,
            timestamp: Timestamp::from_system_time(SystemTime::now()).to_string(),
            version: VERSION.into(),
            manufacturer: vehicle.manufacturer.clone(),
            serial_number: vehicle.serial_number.clone(),
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Order {
    #[serde(flatten)]
    pub header: Header,
    pub order_id: String,
    pub order_update_id: u32,
    pub nodes: Vec<Node>,
    pub edges: Vec<Edge>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Node {
    pub node_id: String,
    pub sequence_id: u32,
    pub released: bool,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub node_position: Option<NodePosition>,
    pub actions: Vec<Action>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct NodePosition {
    pub x: f64,
    pub y: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theta: Option<f64>,
    pub map_id: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Edge {
    pub edge_id: String,
    pub sequence_id: u32,
    pub released: bool,
    pub start_node_id: String,
    pub end_node_id: String,
    pub actions: Vec<Action>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Action {
    pub action_type: String,
    pub action_id: String,
    pub blocking_type: BlockingType,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub action_parameters: Vec<ActionParameter>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "SCREAMING_SNAKE_CASE")]
pub enum BlockingType {
    None,
    Soft,
    Hard,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ActionParameter {
    pub key: String,
    pub value: serde_json::Value,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct InstantActions {
    #[serde(flatten)]
    pub header: Header,
    /// The actions, as VDA 5050 2.0.0 names them.
    pub actions: Vec<Action>,
    /// The same actions under the name of 1.1 and of the 2.0 drafts, which vehicles built on
    /// vda-5050-lib 1.4 still require; the 2.0.0 schema allows the extra property.
    pub instant_actions: Vec<Action>,
}

impl InstantActions {
    pub fn new(header: Header, actions: Vec<Action>) -> Self {
        InstantActions {
            header,
            instant_actions: actions.clone(),
            actions,
        }
    }
}

/// The fields of a vehicle's `state` SkillChain acts on.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct State {
    pub manufacturer: String,
    pub serial_number: String,
    pub order_id: String,
    #[serde(default)]
    pub order_update_id: u32,
    #[serde(default)]
    pub last_node_id: String,
    #[serde(default)]
    pub driving: bool,
    #[serde(default)]
    pub node_states: Vec<serde_json::Value>,
    #[serde(default)]
    pub edge_states: Vec<serde_json::Value>,
    #[serde(default)]
    pub action_states: Vec<ActionState>,
    #[serde(default)]
    pub errors: Vec<VehicleError>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "SCREAMING_SNAKE_CASE")]
pub enum ActionStatus {
    Waiting,
    Initializing,
    Running,
    Paused,
    Finished,
    Failed,
}

#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct ActionState {
    pub action_id: String,
    #[serde(default)]
    pub action_type: Option<String>,
    pub action_status: ActionStatus,
    #[serde(default)]
    pub result_description: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct VehicleError {
    pub error_type: String,
    #[serde(default)]
    pub error_level: String,
    #[serde(default)]
    pub error_description: Option<String>,
    #[serde(default)]
    pub error_references: Vec<ErrorReference>,
}

impl VehicleError {
    /// Whether one of its references is `key` = `value`.
    pub fn refers_to(&self, key: &str, value: &str) -> bool {
        self.error_references
            .iter()
            .any(|r| r.reference_key == key && r.reference_value == value)
    }

    /// `errorType: errorDescription`.
    pub fn describe(&self) -> String {
        match &self.error_description {
            Some(d) => format!("{}: {d}", self.error_type),
            None => self.error_type.clone(),
        }
    }
}

#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct ErrorReference {
    pub reference_key: String,
    pub reference_value: String,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "SCREAMING_SNAKE_CASE")]
pub enum ConnectionState {
    Online,
    Offline,
    Connectionbroken,
}

impl ConnectionState {
    /// As the protocol spells it.
    pub fn as_str(self) -> &'static str {
        match self {
            ConnectionState::Online => "ONLINE",
            ConnectionState::Offline => "OFFLINE",
            ConnectionState::Connectionbroken => "CONNECTIONBROKEN",
        }
    }
}

#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "camelCase")]
struct Connection {
    manufacturer: String,
    serial_number: String,
    connection_state: ConnectionState,
}

/// The part of a vehicle's `factsheet` SkillChain checks: the actions it can do.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Factsheet {
    pub manufacturer: String,
    pub serial_number: String,
    #[serde(default)]
    pub protocol_features: ProtocolFeatures,
}

#[derive(Debug, Clone, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct ProtocolFeatures {
    #[serde(default)]
    pub agv_actions: Vec<AgvAction>,
}

#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct AgvAction {
    pub action_type: String,
}

impl Factsheet {
    /// Whether the vehicle says it can do actions of `action_type`.
    pub fn can(&self, action_type: &str) -> bool {
        self.protocol_features
            .agv_actions
            .iter()
            .any(|a| a.action_type == action_type)
    }
}

/// A message of this vehicle, as SkillChain reads it.
#[derive(Debug, Clone, PartialEq)]
pub enum Heard {
    State(Box<State>),
    Connection(ConnectionState),
    Factsheet(Box<Factsheet>),
}

/// Why a message from the field is ignored.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum Ignored {
    #[error("topic {0:?} is not one of this vehicle's topics that SkillChain reads")]
    OtherTopic(String),
    #[error("{0} bytes is more than the {MAX_MESSAGE_BYTES} bytes a message may have")]
    Oversized(usize),
    #[error("not a VDA 5050 {topic} message: {error}")]
    Malformed { topic: &'static str, error: String },
    #[error("its header names vehicle {manufacturer}/{serial_number}, not this one")]
    OtherVehicle {
        manufacturer: String,
        serial_number: String,
    },
}

/// Reads one message heard on `topic` as a message of `vehicle`, or says why it is ignored.
pub fn hear(vehicle: &VehicleId, topic: &str, payload: &[u8]) -> Result<Heard, Ignored> {
    let Some(which) = ["state", "connection", "factsheet"]
        .into_iter()
        .find(|t| topic == vehicle.topic(t))
    else {
        return Err(Ignored::OtherTopic(topic.to_string()));
    };
    if payload.len() > MAX_MESSAGE_BYTES {
        return Err(Ignored::Oversized(payload.len()));
    }
    let malformed = |e: serde_json::Error| Ignored::Malformed {
        topic: which,
        error: e.to_string(),
    };
    let check = |manufacturer: &str, serial_number: &str| {
        if manufacturer == vehicle.manufacturer && serial_number == vehicle.serial_number {
            Ok(())
        } else {
            Err(Ignored::OtherVehicle {
                manufacturer: manufacturer.to_string(),
                serial_number: serial_number.to_string(),
            })
        }
    };
    match which {
        "state" => {
            let state: State = serde_json::from_slice(payload).map_err(malformed)?;
            check(&state.manufacturer, &state.serial_number)?;
            Ok(Heard::State(Box::new(state)))
        }
        "connection" => {
            let connection: Connection = serde_json::from_slice(payload).map_err(malformed)?;
            check(&connection.manufacturer, &connection.serial_number)?;
            Ok(Heard::Connection(connection.connection_state))
        }
        _ => {
            let factsheet: Factsheet = serde_json::from_slice(payload).map_err(malformed)?;
            check(&factsheet.manufacturer, &factsheet.serial_number)?;
            Ok(Heard::Factsheet(Box::new(factsheet)))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn atlas() -> VehicleId {
        VehicleId {
            manufacturer: "SkillChain".into(),
            serial_number: "atlas-1".into(),
        }
    }

    const STATE: &str = r#"{"headerId":7,"timestamp":"2026-12-17T08:00:00.000Z","version":"2.0.0",
        "manufacturer":"SkillChain","serialNumber":"atlas-1","orderId":"r1:0:1","orderUpdateId":0,
        "lastNodeId":"pickup","lastNodeSequenceId":2,"driving":false,"nodeStates":[],"edgeStates":[],
        "actionStates":[{"actionId":"r1:0:1:pick","actionType":"pick","actionStatus":"FINISHED",
        "resultDescription":"pick action finished"}],"errors":[],"operatingMode":"AUTOMATIC",
        "batteryState":{"batteryCharge":99,"charging":false},"safetyState":{"eStop":"NONE","fieldViolation":false}}"#;

    #[test]
    fn a_state_of_this_vehicle_is_read() {
        let Ok(Heard::State(state)) = hear(
            &atlas(),
            "uagv/v2/SkillChain/atlas-1/state",
            STATE.as_bytes(),
        ) else {
            panic!("the state was not read")
        };
        assert_eq!(state.order_id, "r1:0:1");
        assert_eq!(state.action_states[0].action_status, ActionStatus::Finished);
        let online = br#"{"headerId":1,"timestamp":"2026-12-17T08:00:00Z","version":"2.0.0","manufacturer":"SkillChain","serialNumber":"atlas-1","connectionState":"CONNECTIONBROKEN"}"#;
        assert_eq!(
            hear(&atlas(), "uagv/v2/SkillChain/atlas-1/connection", online),
            Ok(Heard::Connection(ConnectionState::Connectionbroken))
        );
    }

    #[test]
    fn a_factsheet_says_which_actions_the_vehicle_can_do() {
        let text = br#"{"headerId":2,"timestamp":"2026-12-17T08:00:00Z","version":"2.0.0","manufacturer":"SkillChain",
            "serialNumber":"atlas-1","typeSpecification":{"seriesName":"virtual"},
            "protocolFeatures":{"optionalParameters":[],"agvActions":[{"actionType":"pick","actionScopes":["NODE"]}]}}"#;
        let Ok(Heard::Factsheet(factsheet)) =
            hear(&atlas(), "uagv/v2/SkillChain/atlas-1/factsheet", text)
        else {
            panic!("the factsheet was not read")
        };
        assert!(factsheet.can("pick"));
        assert!(!factsheet.can("drop"));
    }

    #[test]
    fn instant_actions_carry_their_list_under_both_names() {
        let stop = Action {
            action_type: "stateRequest".into(),
            action_id: "a1".into(),
            blocking_type: BlockingType::None,
            action_parameters: Vec::new(),
        };
        let text = serde_json::to_value(InstantActions::new(Header::new(&atlas(), 3), vec![stop]))
            .unwrap();
        assert_eq!(text["actions"][0]["actionType"], "stateRequest");
        assert_eq!(text["instantActions"], text["actions"]);
        assert_eq!(text["headerId"], 3);
        assert_eq!(text["version"], "2.0.0");
        assert_eq!(text["serialNumber"], "atlas-1");
    }

    #[test]
    fn bad_messages_from_the_field_are_ignored_with_the_reason() {
        let v = atlas();
        let state_topic = v.topic("state");
        assert!(matches!(
            hear(&v, "uagv/v2/SkillChain/atlas-2/state", STATE.as_bytes()),
            Err(Ignored::OtherTopic(_))
        ));
        assert!(matches!(
            hear(&v, &state_topic, b"{\"orderId\": 3"),
            Err(Ignored::Malformed { topic: "state", .. })
        ));
        assert!(matches!(
            hear(&v, &state_topic, br#"{"manufacturer":"SkillChain"}"#),
            Err(Ignored::Malformed { .. })
        ));
        let huge = format!(
            "{}{}",
            STATE.trim_end_matches('}'),
            format_args!(",\"pad\":\"{}\"}}", "x".repeat(MAX_MESSAGE_BYTES))
        );
        assert_eq!(
            hear(&v, &state_topic, huge.as_bytes()),
            Err(Ignored::Oversized(huge.len()))
        );
        let impostor = STATE.replace(
            "\"serialNumber\":\"atlas-1\"",
            "\"serialNumber\":\"atlas-2\"",
        );
        assert!(hear(&v, &state_topic, impostor.as_bytes())
            .unwrap_err()
            .to_string()
            .contains("SkillChain/atlas-2, not this one"));
    }
}
