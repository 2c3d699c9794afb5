//! An in-memory vehicle for the unit tests: it takes orders as an AgvController does (state with
//! the order's nodes, edges and WAITING actions; then RUNNING; then the last node reached and
//! FINISHED, or FAILED with an `orderActionError` for the action types it is told to fail), and
//! answers `stateRequest` and `factsheetRequest` (its factsheet lists the actions it is given).

use crate::vda5050::link::{Inbound, LinkError, VehicleLink};
use crate::vda5050::messages::{InstantActions, Order, VehicleId};
use async_trait::async_trait;
use serde_json::{json, Value};
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tokio::sync::{broadcast, watch};

struct Shared {
    vehicle: VehicleId,
    state: Mutex<Value>,
    orders: Mutex<Vec<Order>>,
    inbound: broadcast::Sender<Inbound>,
    link_up: watch::Sender<bool>,
    /// Whether it is reachable: a vehicle whose connection broke hears nothing.
    online: Mutex<bool>,
    fail: Vec<String>,
    actions: Mutex<Vec<String>>,
    state_requests: Mutex<usize>,
    pace: Duration,
}

#[derive(Clone)]
pub struct FakeVehicle(Arc<Shared>);

impl FakeVehicle {
    pub fn new(vehicle: VehicleId, at_node: &str, fail: &[&str]) -> Self {
        let state = json!({
            "headerId": 0, "timestamp": "2026-12-17T08:00:00Z", "version": "2.0.0",
            "manufacturer": vehicle.manufacturer, "serialNumber": vehicle.serial_number,
            "orderId": "", "orderUpdateId": 0, "lastNodeId": at_node, "lastNodeSequenceId": 0,
            "driving": false, "nodeStates": [], "edgeStates": [], "actionStates": [], "errors": [],
        });
        FakeVehicle(Arc::new(Shared {
            vehicle,
            state: Mutex::new(state),
            orders: Mutex::new(Vec::new()),
            inbound: broadcast::channel(64).0,
            link_up: watch::channel(true).0,
            online: Mutex::new(true),
            fail: fail.iter().map(|s| s.to_string()).collect(),
            actions: Mutex::new(Vec::new()),
            state_requests: Mutex::new(0),
            pace: Duration::from_millis(20),
        }))
    }

    /// The DApp's own link to the broker goes down or up.
    pub fn link(&self, up: bool) {
        self.0.link_up.send_replace(up);
    }

    /// The action types its factsheet lists.
    pub fn offers(&self, action_types: &[&str]) {
        *self.0.actions.lock().unwrap() = action_types.iter().map(|s| s.to_string()).collect();
    }

    /// Every order it was sent.
    pub fn orders(&self) -> Vec<Order> {
        self.0.orders.lock().unwrap().clone()
    }

    /// How many `stateRequest`s it heard.
    pub fn state_requests(&self) -> usize {
        *self.0.state_requests.lock().unwrap()
    }

    /// Hands the DApp a raw message, as the broker would.
    pub fn inject(&self, topic: &str, payload: &[u8]) {
        let _ = self.0.inbound.send(Inbound {
            topic: topic.to_string(),
            payload: Arc::from(payload),
        });
    }

    /// Publishes its `connection` (e.g. the last will, CONNECTIONBROKEN).
    pub fn connection(&self, state: &str) {
        *self.0.online.lock().unwrap() = state == "ONLINE";
        let message = json!({
            "headerId": 1, "timestamp": "2026-12-17T08:00:00Z", "version": "2.0.0",
            "manufacturer": self.0.vehicle.manufacturer, "serialNumber": self.0.vehicle.serial_number,
            "connectionState": state,
        });
        self.inject(
            &self.0.vehicle.topic("connection"),
            message.to_string().as_bytes(),
        );
    }

    /// Changes its state without publishing it (the state is lost on its way).
    pub fn quietly(&self, change: impl FnOnce(&mut Value)) {
        change(&mut self.0.state.lock().unwrap());
    }

    /// Changes its state and publishes it.
    pub fn update(&self, change: impl FnOnce(&mut Value)) {
        let text = {
            let mut state = self.0.state.lock().unwrap();
            change(&mut state);
            state.to_string()
        };
        self.inject(&self.0.vehicle.topic("state"), text.as_bytes());
    }

    fn take(&self, order: Order) {
        let actions: Vec<_> = order.nodes.iter().flat_map(|n| n.actions.clone()).collect();
        let last = order
            .nodes
            .last()
            .expect("orders have nodes")
            .node_id
            .clone();
        let status = |s: &str| -> Value {
            actions
                .iter()
                .map(|a| json!({"actionId": a.action_id, "actionType": a.action_type, "actionStatus": s}))
                .collect()
        };
        let nodes: Value = order
            .nodes
            .iter()
            .map(|n| json!({"nodeId": n.node_id, "sequenceId": n.sequence_id, "released": true}))
            .collect();
        let edges: Value = order
            .edges
            .iter()
            .map(|e| json!({"edgeId": e.edge_id, "sequenceId": e.sequence_id, "released": true}))
            .collect();
        let (waiting, running) = (status("WAITING"), status("RUNNING"));
        let id = order.order_id.clone();
        self.0.orders.lock().unwrap().push(order);
        self.update(|s| {
            s["orderId"] = json!(id);
            s["nodeStates"] = nodes;
            s["edgeStates"] = edges;
            s["actionStates"] = waiting;
            s["errors"] = json!([]);
        });
        let me = self.clone();
        tokio::spawn(async move {
            tokio::time::sleep(me.0.pace).await;
            me.update(|s| s["actionStates"] = running);
            tokio::time::sleep(me.0.pace).await;
            let failed: Vec<_> = actions
                .iter()
                .filter(|a| me.0.fail.contains(&a.action_type))
                .collect();
            me.update(|s| {
                s["lastNodeId"] = json!(last);
                s["nodeStates"] = json!([]);
                s["edgeStates"] = json!([]);
                s["actionStates"] = actions
                    .iter()
                    .map(|a| {
                        let failed = me.0.fail.contains(&a.action_type);
                        json!({"actionId": a.action_id, "actionType": a.action_type,
                               "actionStatus": if failed { "FAILED" } else { "FINISHED" },
                               "resultDescription": format!("{} {}", a.action_type, if failed { "failed" } else { "done" })})
                    })
                    .collect();
                s["errors"] = failed
                    .iter()
                    .map(|a| json!({"errorType": "orderActionError", "errorLevel": "WARNING",
                                     "errorDescription": "torch offline",
                                     "errorReferences": [{"referenceKey": "actionId", "referenceValue": a.action_id}]}))
                    .collect();
            });
        });
    }
}

#[async_trait]
impl VehicleLink for FakeVehicle {
    async fn publish(&self, topic: &str, payload: Vec<u8>) -> Result<(), LinkError> {
        if !*self.0.online.lock().unwrap() {
            return Ok(());
        }
        match topic {
            "order" => {
                let order: Order =
                    serde_json::from_slice(&payload).map_err(|e| LinkError(e.to_string()))?;
                self.take(order);
            }
            "instantActions" => {
                let actions: InstantActions =
                    serde_json::from_slice(&payload).map_err(|e| LinkError(e.to_string()))?;
                if actions
                    .actions
                    .iter()
                    .any(|a| a.action_type == "stateRequest")
                {
                    *self.0.state_requests.lock().unwrap() += 1;
                    self.update(|_| {});
                }
                if actions
                    .actions
                    .iter()
                    .any(|a| a.action_type == "factsheetRequest")
                {
                    let agv_actions: Vec<Value> = self
                        .0
                        .actions
                        .lock()
                        .unwrap()
                        .iter()
                        .map(|a| json!({"actionType": a, "actionScopes": ["NODE"]}))
                        .collect();
                    let factsheet = json!({
                        "headerId": 0, "timestamp": "2026-12-17T08:00:00Z", "version": "2.0.0",
                        "manufacturer": self.0.vehicle.manufacturer, "serialNumber": self.0.vehicle.serial_number,
                        "protocolFeatures": {"optionalParameters": [], "agvActions": agv_actions},
                    });
                    self.inject(
                        &self.0.vehicle.topic("factsheet"),
                        factsheet.to_string().as_bytes(),
                    );
                }
            }
            other => {
                return Err(LinkError(format!(
                    "a master control does not publish on {other}"
                )))
            }
        }
        Ok(())
    }

    fn subscribe(&self) -> broadcast::Receiver<Inbound> {
        self.0.inbound.subscribe()
    }

    fn connected(&self) -> watch::Receiver<bool> {
        self.0.link_up.subscribe()
    }
}
