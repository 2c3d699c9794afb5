//! The `vda5050` executor: a step is one VDA 5050 order to the robot's vehicle.
//!
//! - Where: the plan is grounded on the catalog's site map ([`SiteMap::ground`], from the
//!   feasibility witness), so each step has a node; the order drives from the vehicle's
//!   `lastNodeId` to that node (one node when it is there already) and carries the skill's node
//!   action (`pick`, `drop`, `Join`, …; none for Navigate) on the last node.
//! - The order id is the step's key, `requestId:stepIndex:attempt`, so an order is never mistaken
//!   for another, and before sending it the executor asks the vehicle for its state
//!   (`stateRequest`) when the step was under way before the DApp restarted: a vehicle already on
//!   this order is followed, never sent the order again, and one that finished it completes the
//!   step at once. A step not under way before goes out on the vehicle's last state (connection
//!   not broken, a state heard), sparing the round trip: only this DApp's orders move the vehicle.
//! - Then it follows `state` until every action of the order is FINISHED and no node or edge is
//!   left (→ `CompleteTask` with what the vehicle reported), or an action is FAILED or the vehicle
//!   refuses the order (→ `FailTask` with `actionStatus`, `resultDescription` and the errors).
//! - The vehicle's connection going CONNECTIONBROKEN or OFFLINE (its MQTT last will) fails the
//!   step if it is not ONLINE again within `reconnect_grace` of the DApp's own link being up
//!   ([`online_again`]): a broker going down sends every vehicle's last will and takes the DApp's
//!   link with it, and they all come back together. A state heard after the last will counts as
//!   ONLINE (a vehicle on vda-5050-lib publishes ONLINE only when it starts, so after a broker
//!   restart its states are the only sign), and the vehicle is asked for one while waiting.
//! - At start-up ([`Vda5050::check_factsheet`]) the vehicle is asked for its factsheet
//!   (`factsheetRequest`), and a vehicle that lacks the action of a skill its robot type is
//!   registered with is refused, naming the skills.
//! - While it follows an order, a vehicle silent for [`STATE_SILENCE`] is asked for its state
//!   again: a state lost while the broker or the link was down is not waited for forever.
//! - Messages from the field are parsed defensively ([`hear`]): another topic, oversized,
//!   malformed, another vehicle's header → ignored with a log line; so is, once the vehicle has
//!   been on an order of this DApp, a state about an orderId it never sent; and no state about
//!   another order ends a step. Nothing ignored reaches the ledger.

use crate::executor::{Executor, Step};
use crate::journal::StepOutcome;
use crate::vda5050::link::{Inbound, MqttConfig, MqttLink, VehicleLink};
use crate::vda5050::messages::{
    hear, Action, ActionParameter, BlockingType, ConnectionState, Edge, Factsheet, Header, Heard,
    InstantActions, Node, NodePosition, Order, State, VehicleId,
};
use crate::vda5050::progress::{judge, lacking, Progress};
use async_trait::async_trait;
use serde_json::json;
use skillchain_api::planner::MAX_REASON_BYTES;
use skillchain_plan::{parse_plan, Catalog, Conditions};
use skillchain_site::{SiteMap, SiteNode, Target};
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::sync::{broadcast, watch};

/// How long the vehicle has to answer a `stateRequest`.
const STATE_WAIT: Duration = Duration::from_secs(10);
/// How long the vehicle has to send its factsheet at start-up (it may still be connecting).
const FACTSHEET_WAIT: Duration = Duration::from_secs(30);
/// How long a vehicle on an order may stay silent before it is asked for its state again.
pub const STATE_SILENCE: Duration = Duration::from_secs(3);

/// What the DApp knows of its vehicle, from the messages it accepted.
#[derive(Debug, Clone, Default)]
pub struct View {
    pub state: Option<Arc<State>>,
    /// How many states were accepted so far (a fresh one is a higher count).
    pub states_heard: u64,
    pub connection: Option<ConnectionState>,
    pub factsheet: Option<Arc<Factsheet>>,
    /// Whether the DApp's own link to the broker is up.
    pub link_up: bool,
}

/// Whether the vehicle is ONLINE again within `grace` of the DApp's own link being up; the
/// grace starts again each time the link comes back (module docs).
pub async fn online_again(view: &mut watch::Receiver<View>, grace: Duration) -> bool {
    loop {
        if view.wait_for(|v| v.link_up).await.is_err() {
            return false;
        }
        let online_or_down =
            view.wait_for(|v| v.connection == Some(ConnectionState::Online) || !v.link_up);
        match tokio::time::timeout(grace, online_or_down).await {
            Ok(Ok(v)) if v.link_up => return true,
            Ok(Ok(_)) => continue,
            _ => return false,
        }
    }
}

/// The start of `text`, at most `limit` bytes, cut at a character boundary.
fn first_bytes(text: &str, limit: usize) -> &str {
    let mut end = text.len().min(limit);
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    &text[..end]
}

/// Drives one robot instance's vehicle.
pub struct Vda5050 {
    link: Arc<dyn VehicleLink>,
    vehicle: VehicleId,
    robot_id: String,
    catalog: Catalog,
    conditions: Conditions,
    site: SiteMap,
    view: watch::Receiver<View>,
    orders: Arc<Orders>,
    order_header_ids: AtomicU32,
    instant_header_ids: AtomicU32,
    reconnect_grace: Duration,
}

/// The vehicle the site map gives `robot_id`.
fn vehicle_of(site: &SiteMap, robot_id: &str) -> Result<VehicleId, String> {
    let v = site
        .vehicles
        .get(robot_id)
        .ok_or_else(|| format!("robot {robot_id} has no vehicle in the catalog's site map"))?;
    Ok(VehicleId {
        manufacturer: v.manufacturer.clone(),
        serial_number: v.serial_number.clone(),
    })
}

impl Vda5050 {
    /// An executor for `robot_id`'s vehicle as the site map names it; it starts listening to the
    /// vehicle at once.
    pub fn new(
        link: Arc<dyn VehicleLink>,
        robot_id: &str,
        catalog: Catalog,
        conditions: Conditions,
        site: SiteMap,
        reconnect_grace: Duration,
    ) -> Result<Self, String> {
        let vehicle = vehicle_of(&site, robot_id)?;
        let (tx, view) = watch::channel(View::default());
        let orders = Arc::new(Orders::default());
        let tx = Arc::new(tx);
        tokio::spawn(listen(
            link.subscribe(),
            vehicle.clone(),
            orders.clone(),
            tx.clone(),
        ));
        let mut connected = link.connected();
        tokio::spawn(async move {
            loop {
                let up = *connected.borrow_and_update();
                tx.send_modify(|v| v.link_up = up);
                if connected.changed().await.is_err() {
                    return;
                }
            }
        });
        Ok(Vda5050 {
            link,
            vehicle,
            robot_id: robot_id.into(),
            catalog,
            conditions,
            site,
            view,
            orders,
            order_header_ids: AtomicU32::new(0),
            instant_header_ids: AtomicU32::new(0),
            reconnect_grace,
        })
    }

    /// The executor of `robot_id` as a catalog file (`catalog_json`, with a `siteMap` naming
    /// the vehicle) describes it, talking to the vehicle through the broker `mqtt` names.
    pub fn over_mqtt(
        catalog_json: &str,
        robot_id: &str,
        mqtt: &MqttConfig,
        reconnect_grace: Duration,
    ) -> Result<Self, String> {
        let catalog = Catalog::from_json(catalog_json).map_err(|e| e.to_string())?;
        let conditions =
            Conditions::from_catalog_json(catalog_json, &catalog).map_err(|e| e.to_string())?;
        let site = SiteMap::from_catalog_json(catalog_json, &catalog, &conditions)
            .map_err(|e| e.to_string())?
            .ok_or("the catalog has no siteMap section")?;
        let vehicle = vehicle_of(&site, robot_id)?;
        let link = MqttLink::connect(mqtt, vehicle)?;
        Vda5050::new(
            Arc::new(link),
            robot_id,
            catalog,
            conditions,
            site,
            reconnect_grace,
        )
    }

    /// The vehicle's connection as last heard, changing as it changes.
    pub fn view(&self) -> watch::Receiver<View> {
        self.view.clone()
    }

    /// The next header of a topic whose header ids come from `ids` (each topic counts its own).
    fn header(&self, ids: &AtomicU32) -> Header {
        Header::new(&self.vehicle, ids.fetch_add(1, Ordering::Relaxed))
    }

    /// The node step `step` happens at.
    fn node_of(&self, step: &Step) -> Result<&SiteNode, String> {
        let plan = parse_plan(&step.plan, &self.catalog)
            .map_err(|e| format!("the plan {:?} does not parse: {e}", step.plan))?;
        let targets = self
            .site
            .ground(plan.steps(), &self.conditions)
            .map_err(|e| format!("the plan cannot be grounded on the site map: {e}"))?;
        let id = match targets.get(step.step_index) {
            Some(Target::Node(id)) => id.clone(),
            Some(Target::Home) => {
                let v = &self.site.vehicles[&self.robot_id];
                v.home
                    .clone()
                    .or_else(|| self.site.stations.get(&step.robot_type).cloned())
                    .ok_or_else(|| format!("vehicle of {} has no home", self.robot_id))?
            }
            None => return Err(format!("the plan has no step {}", step.step_index)),
        };
        self.site
            .node(&id)
            .ok_or_else(|| format!("node {id} is not on the site map"))
    }

    fn position(&self, node: &SiteNode) -> NodePosition {
        NodePosition {
            x: node.x,
            y: node.y,
            theta: node.theta,
            map_id: self.site.map_id.clone(),
        }
    }

    /// The order of a step: from where the vehicle is to `target`, the skill's action there.
    pub fn order(&self, order_id: &str, step: &Step, from: &str, target: &SiteNode) -> Order {
        let skill = skillchain_plan::Step::new(step.robot_type.clone(), step.skill.clone());
        let actions: Vec<Action> = self
            .site
            .action(&skill)
            .and_then(|a| {
                let action_type = a.action_type.clone()?;
                Some(Action {
                    action_id: format!("{order_id}:{action_type}"),
                    action_type,
                    blocking_type: BlockingType::Hard,
                    action_parameters: a
                        .action_parameters
                        .iter()
                        .map(|(key, value)| ActionParameter {
                            key: key.clone(),
                            value: value.clone(),
                        })
                        .collect(),
                })
            })
            .into_iter()
            .collect();
        // The first node is where the vehicle is: without a position, so that the vehicle
        // starts from where it really stands, whatever a state said.
        let start = Node {
            node_id: from.to_string(),
            sequence_id: 0,
            released: true,
            node_position: None,
            actions: Vec::new(),
        };
        let (nodes, edges) = if from == target.id {
            (vec![Node { actions, ..start }], Vec::new())
        } else {
            let end = Node {
                node_id: target.id.clone(),
                sequence_id: 2,
                released: true,
                node_position: Some(self.position(target)),
                actions,
            };
            let edge = Edge {
                edge_id: format!("{from}->{}", target.id),
                sequence_id: 1,
                released: true,
                start_node_id: from.to_string(),
                end_node_id: target.id.clone(),
                actions: Vec::new(),
            };
            (vec![start, end], vec![edge])
        };
        Order {
            header: self.header(&self.order_header_ids),
            order_id: order_id.to_string(),
            order_update_id: 0,
            nodes,
            edges,
        }
    }

    /// Publishes the instant action `action_type` (`stateRequest`, `factsheetRequest`).
    async fn request(&self, action_type: &str) -> Result<(), String> {
        let request = InstantActions::new(
            self.header(&self.instant_header_ids),
            vec![Action {
                action_type: action_type.into(),
                action_id: format!("skillchain-{action_type}-{}", crate::journal::now_ms()),
                blocking_type: BlockingType::None,
                action_parameters: Vec::new(),
            }],
        );
        let payload = serde_json::to_vec(&request).expect("instant actions serialise");
        self.link
            .publish("instantActions", payload)
            .await
            .map_err(|e| e.to_string())
    }

    /// Asks the vehicle for its factsheet and refuses a vehicle that cannot do a skill its
    /// robot type is registered with (module docs).
    pub async fn check_factsheet(&self) -> Result<(), String> {
        let who = format!(
            "{}/{}",
            self.vehicle.manufacturer, self.vehicle.serial_number
        );
        let robot_type = self
            .catalog
            .robot_types
            .iter()
            .find(|t| t.instances.contains(&self.robot_id))
            .ok_or_else(|| {
                format!(
                    "robot {} is no instance of a robot type of the catalog",
                    self.robot_id
                )
            })?;
        let mut view = self.view.clone();
        let started = Instant::now();
        // Asked again now and then: a vehicle still connecting does not hear the first request.
        let factsheet = loop {
            self.request("factsheetRequest").await?;
            match tokio::time::timeout(STATE_SILENCE, view.wait_for(|v| v.factsheet.is_some())).await {
                Ok(Ok(v)) => break v.factsheet.clone().expect("waited for it"),
                Ok(Err(_)) => return Err("the vehicle link closed".into()),
                Err(_) if started.elapsed() >= FACTSHEET_WAIT => {
                    return Err(format!(
                        "vehicle {who} sent no factsheet within {} s of asking (factsheetRequest); SkillChain cannot tell whether it can do {}'s skills",
                        FACTSHEET_WAIT.as_secs(),
                        robot_type.name
                    ))
                }
                Err(_) => {}
            }
        };
        let missing = lacking(&self.site, robot_type, &factsheet);
        if missing.is_empty() {
            tracing::info!(vehicle = %who, "the vehicle's factsheet lists the actions of every skill of {}", robot_type.name);
            Ok(())
        } else {
            Err(format!(
                "vehicle {who}'s factsheet lacks the actions of skills {} is registered with: {}; give the vehicle those actions or take the skills out of the catalog",
                robot_type.name,
                missing.join(", ")
            ))
        }
    }

    /// When `current` says the vehicle's connection broke: whether it is back within the grace
    /// (asked for its state meanwhile: a vehicle back on a restarted broker says so by its states,
    /// as vda-5050-lib publishes ONLINE only when it starts), or why order `order_id` is lost.
    /// False when the connection was not broken.
    async fn back(
        &self,
        view: &mut watch::Receiver<View>,
        current: &View,
        order_id: &str,
    ) -> Result<bool, String> {
        let Some(broken @ (ConnectionState::Connectionbroken | ConnectionState::Offline)) =
            current.connection
        else {
            return Ok(false);
        };
        let asking = async {
            loop {
                tokio::time::sleep(Duration::from_millis(500)).await;
                let _ = self.request("stateRequest").await;
            }
        };
        let back = tokio::select! {
            back = online_again(view, self.reconnect_grace) => back,
            _ = asking => unreachable!("asking never ends"),
        };
        if back {
            Ok(true)
        } else {
            Err(format!(
                "the vehicle's connection is {} (its MQTT last will) and was not ONLINE again within {} ms; order {order_id} is lost with it",
                broken.as_str(),
                self.reconnect_grace.as_millis()
            ))
        }
    }

    /// The vehicle's last state, when it is enough to send a new order: the step was not
    /// under way before a restart of the DApp (then the vehicle may have its order already, and
    /// only a fresh state tells), its connection was not broken, and a state was heard. A vehicle moves
    /// only on an order of this DApp, so the last state still says where it stands; sparing the
    /// stateRequest round trip shortens every step (the restart case asks, as before).
    fn known_state(&self, step: &Step, now: &View) -> Option<Arc<State>> {
        let broken = matches!(
            now.connection,
            Some(ConnectionState::Connectionbroken | ConnectionState::Offline)
        );
        if step.resumed || broken {
            return None;
        }
        now.state.clone()
    }

    /// Asks for the vehicle's state and waits for a fresh one.
    async fn fresh_state(&self) -> Result<Arc<State>, String> {
        let mut view = self.view.clone();
        let before = view.borrow_and_update().states_heard;
        self.request("stateRequest").await?;
        let fresh =
            tokio::time::timeout(STATE_WAIT, view.wait_for(|v| v.states_heard > before)).await;
        match fresh {
            Ok(Ok(v)) => Ok(v.state.clone().expect("a state was heard")),
            _ => Err(format!(
                "vehicle {}/{} sent no state within {} s of a stateRequest (connection: {})",
                self.vehicle.manufacturer,
                self.vehicle.serial_number,
                STATE_WAIT.as_secs(),
                self.view
                    .borrow()
                    .connection
                    .map_or("never heard", ConnectionState::as_str)
            )),
        }
    }

    async fn run(&self, step: &Step) -> Result<serde_json::Value, String> {
        let started = Instant::now();
        let target = self.node_of(step)?;
        let order_id = format!("{}:{}:{}", step.request_id, step.step_index, step.attempt);
        self.orders
            .ours
            .lock()
            .expect("not poisoned")
            .insert(order_id.clone());
        let now = self.view.borrow().clone();
        self.back(&mut self.view.clone(), &now, &order_id).await?;
        let state = match self.known_state(step, &now) {
            Some(state) => state,
            None => self.fresh_state().await?,
        };
        let mut order = self.order(&order_id, step, &state.last_node_id, target);
        let sent = if state.order_id == order_id {
            tracing::info!(
                order_id,
                "the vehicle has this order already; following it, not sending it again"
            );
            // The order as sent: the node it drives from is the one it started at.
            if let Some(first) = state
                .node_states
                .first()
                .and_then(|n| n.get("nodeId"))
                .and_then(|n| n.as_str())
            {
                order = self.order(&order_id, step, first, target);
            }
            false
        } else {
            let payload = serde_json::to_vec(&order).expect("an order serialises");
            self.link
                .publish("order", payload)
                .await
                .map_err(|e| e.to_string())?;
            tracing::info!(order_id, node = %target.id, from = %state.last_node_id, "order sent");
            true
        };
        let mut accepted_ms = None;
        let mut view = self.view.clone();
        loop {
            let current = view.borrow_and_update().clone();
            if self.back(&mut view, &current, &order_id).await? {
                continue;
            }
            if let Some(state) = &current.state {
                if accepted_ms.is_none() && state.order_id == order_id {
                    accepted_ms = Some(started.elapsed().as_millis() as u64);
                }
                match judge(&order, state) {
                    Progress::Pending => {}
                    Progress::Failed(reason) => return Err(reason),
                    Progress::Finished(actions) => {
                        let last = actions.last();
                        return Ok(json!({
                            "executor": "vda5050",
                            "vehicle": format!("{}/{}", self.vehicle.manufacturer, self.vehicle.serial_number),
                            "orderId": order_id,
                            "node": target.id,
                            "lastNodeId": state.last_node_id,
                            "actionType": last.and_then(|a| a.action_type.clone()),
                            "actionStatus": last.map(|a| a.action_status),
                            "resultDescription": last.and_then(|a| a.result_description.clone()),
                            "orderSent": sent,
                            "resumed": step.resumed,
                            "acceptedAfterMs": accepted_ms,
                            "durationMs": started.elapsed().as_millis() as u64,
                        }));
                    }
                }
            }
            match tokio::time::timeout(STATE_SILENCE, view.changed()).await {
                Ok(Ok(())) => {}
                Ok(Err(_)) => return Err("the vehicle link closed".into()),
                Err(_) => {
                    tracing::info!(
                        order_id,
                        "the vehicle has been silent; asking for its state"
                    );
                    if let Err(e) = self.request("stateRequest").await {
                        tracing::warn!(error = %e, "cannot ask the vehicle for its state");
                    }
                }
            }
        }
    }
}

#[async_trait]
impl Executor for Vda5050 {
    async fn execute(&self, step: &Step) -> StepOutcome {
        match self.run(step).await {
            Ok(result) => StepOutcome::Completed { result },
            Err(reason) => StepOutcome::Failed {
                reason: first_bytes(&reason, MAX_REASON_BYTES).to_string(),
            },
        }
    }
}

/// The orders this DApp run sent or follows, and whether the vehicle has been on one of them.
/// Until it has, any state is taken (it says where the vehicle is, e.g. on an order of an
/// earlier run); from then on a state about an order that is not one of ours is ignored.
#[derive(Default)]
struct Orders {
    ours: std::sync::Mutex<std::collections::BTreeSet<String>>,
    anchored: std::sync::atomic::AtomicBool,
}

impl Orders {
    /// Whether a state about `order_id` is news (module docs).
    fn admits(&self, order_id: &str) -> bool {
        let ours = self.ours.lock().expect("not poisoned").contains(order_id);
        if ours {
            self.anchored.store(true, Ordering::Relaxed);
        }
        ours || order_id.is_empty() || !self.anchored.load(Ordering::Relaxed)
    }
}

/// Reads what the broker hands over into the [`View`]; logs what it ignores.
async fn listen(
    mut inbound: broadcast::Receiver<Inbound>,
    vehicle: VehicleId,
    orders: Arc<Orders>,
    view: Arc<watch::Sender<View>>,
) {
    loop {
        let message = match inbound.recv().await {
            Ok(m) => m,
            Err(broadcast::error::RecvError::Lagged(n)) => {
                tracing::warn!(
                    missed = n,
                    "fell behind the vehicle's messages; the next state tells where it is"
                );
                continue;
            }
            Err(broadcast::error::RecvError::Closed) => return,
        };
        match hear(&vehicle, &message.topic, &message.payload) {
            Ok(Heard::State(state)) if !orders.admits(&state.order_id) => {
                tracing::warn!(topic = %message.topic, order_id = %state.order_id, "ignored a message from the field: a state for an orderId this DApp never sent")
            }
            Ok(Heard::State(state)) => view.send_modify(|v| {
                v.state = Some(Arc::from(state));
                v.states_heard += 1;
                // A vehicle that sends its state is connected, whatever its last will said.
                if v.connection.is_some_and(|c| c != ConnectionState::Online) {
                    tracing::info!(
                        "the vehicle sends its state again after its last will; it is back"
                    );
                    v.connection = Some(ConnectionState::Online);
                }
            }),
            Ok(Heard::Factsheet(f)) => view.send_modify(|v| v.factsheet = Some(Arc::from(f))),
            Ok(Heard::Connection(c)) => {
                tracing::info!(connection = ?c, "vehicle connection");
                view.send_modify(|v| v.connection = Some(c))
            }
            Err(why) => {
                tracing::warn!(topic = %message.topic, bytes = message.payload.len(), reason = %why, "ignored a message from the field")
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vda5050::fake::FakeVehicle;
    use skillchain_api::time::Timestamp;
    use skillchain_plan::catalog::SKILLCHAIN_RTD_CATALOG_JSON;
    use std::time::SystemTime;

    const PLAN: &str = "Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Vulcan:Paint;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit";

    fn vehicle(serial: &str) -> VehicleId {
        VehicleId {
            manufacturer: "SkillChain".into(),
            serial_number: serial.into(),
        }
    }

    fn executor(robot_id: &str, fake: &FakeVehicle) -> Vda5050 {
        let catalog = Catalog::skillchain_rtd();
        let conditions = Conditions::skillchain_rtd();
        let site = SiteMap::from_catalog_json(SKILLCHAIN_RTD_CATALOG_JSON, &catalog, &conditions)
            .unwrap()
            .unwrap();
        Vda5050::new(
            Arc::new(fake.clone()),
            robot_id,
            catalog,
            conditions,
            site,
            Duration::from_millis(200),
        )
        .unwrap()
    }

    fn step(index: usize, robot_type: &str, skill: &str) -> Step {
        Step {
            request_id: "r1".into(),
            step_index: index,
            step_count: 8,
            attempt: 1,
            robot_id: "atlas-1".into(),
            robot_type: robot_type.into(),
            skill: skill.into(),
            plan: PLAN.into(),
            deadline: Timestamp::new(1_800_000_000, 0),
            started_at: SystemTime::now(),
            resumed: false,
        }
    }

    async fn run(executor: &Vda5050, step: &Step) -> StepOutcome {
        tokio::time::timeout(Duration::from_secs(5), executor.execute(step))
            .await
            .expect("the step ends")
    }

    /// The result of `step`, which must complete.
    async fn completed(executor: &Vda5050, step: &Step) -> serde_json::Value {
        match run(executor, step).await {
            StepOutcome::Completed { result } => result,
            failed => panic!("the step did not complete: {failed:?}"),
        }
    }

    #[tokio::test]
    async fn a_navigate_is_an_order_to_the_grounded_node_and_completes_with_the_vehicles_report() {
        let fake = FakeVehicle::new(vehicle("atlas-1"), "atlas-1-home", &[]);
        let atlas = executor("atlas-1", &fake);
        let result = completed(&atlas, &step(2, "Atlas", "Navigate")).await;
        assert_eq!(result["node"], "vulcan-station");
        assert_eq!(result["lastNodeId"], "vulcan-station");
        assert_eq!(result["orderId"], "r1:2:1");
        let orders = fake.orders();
        assert_eq!(orders.len(), 1);
        let order = &orders[0];
        assert_eq!(
            order
                .nodes
                .iter()
                .map(|n| n.node_id.as_str())
                .collect::<Vec<_>>(),
            ["atlas-1-home", "vulcan-station"]
        );
        assert_eq!(order.edges[0].start_node_id, "atlas-1-home");
        assert!(order.nodes.iter().all(|n| n.actions.is_empty()));
        // Grasp at the node the vehicle is at: one node, the pick action with its parameters.
        let result = completed(&atlas, &step(5, "Atlas", "Grasp")).await;
        assert_eq!(result["actionType"], "pick");
        assert_eq!(result["actionStatus"], "FINISHED");
        assert_eq!(result["resultDescription"], "pick done");
        let grasp = &fake.orders()[1];
        assert_eq!(grasp.nodes.len(), 1);
        assert_eq!(grasp.nodes[0].node_id, "vulcan-station");
        assert_eq!(grasp.nodes[0].actions[0].action_parameters.len(), 2);
        // Asked for its state once, before the first order: the second went out on the state
        // the first one ended with.
        assert_eq!(fake.state_requests(), 1);
    }

    #[tokio::test]
    async fn a_failed_action_fails_the_step_with_the_vehicles_words() {
        let fake = FakeVehicle::new(vehicle("vulcan-1"), "vulcan-station", &["Paint"]);
        let vulcan = executor("vulcan-1", &fake);
        let StepOutcome::Failed { reason } = run(&vulcan, &step(4, "Vulcan", "Paint")).await else {
            panic!("the step completed")
        };
        assert!(reason.contains("action Paint (r1:4:1:Paint) FAILED: Paint failed; errors: orderActionError: torch offline"), "{reason}");
    }

    #[tokio::test]
    async fn a_restarted_dapp_follows_the_order_on_the_vehicle_and_never_sends_it_again() {
        let fake = FakeVehicle::new(vehicle("atlas-1"), "pickup", &[]);
        // The vehicle finished the order before the DApp came back.
        fake.update(|s| {
            s["orderId"] = json!("r1:1:1");
            s["actionStates"] = json!([{"actionId": "r1:1:1:pick", "actionType": "pick", "actionStatus": "FINISHED", "resultDescription": "picked"}]);
        });
        let atlas = executor("atlas-1", &fake);
        let mut resumed = step(1, "Atlas", "Grasp");
        resumed.resumed = true;
        let result = completed(&atlas, &resumed).await;
        assert_eq!(result["orderSent"], false);
        assert_eq!(result["resultDescription"], "picked");
        assert!(fake.orders().is_empty(), "the order was sent again");
    }

    #[tokio::test]
    async fn bad_messages_and_other_orders_states_never_end_a_step() {
        let fake = FakeVehicle::new(vehicle("atlas-1"), "atlas-1-home", &[]);
        let atlas = executor("atlas-1", &fake);
        let mut view = atlas.view();
        let finished_elsewhere = |s: &mut serde_json::Value| {
            s["orderId"] = json!("someone-else");
            s["nodeStates"] = json!([]);
        };
        fake.update(finished_elsewhere);
        view.wait_for(|v| v.states_heard == 1).await.unwrap();
        let state = view.borrow().state.clone().unwrap();
        let order = atlas.order(
            "r1:0:1",
            &step(0, "Atlas", "Navigate"),
            "atlas-1-home",
            atlas.site.node("pickup").unwrap(),
        );
        assert_eq!(judge(&order, &state), Progress::Pending);
        let topic = vehicle("atlas-1").topic("state");
        fake.inject(&topic, b"{not json");
        fake.inject(&topic, &vec![b' '; 70_000]);
        fake.inject(
            &vehicle("atlas-2").topic("state"),
            state_json("r1:0:1").as_bytes(),
        );
        fake.inject(
            &topic,
            state_json("r1:0:1")
                .replace("atlas-1\"", "atlas-9\"")
                .as_bytes(),
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
        assert_eq!(
            view.borrow().states_heard,
            1,
            "a bad message was taken for a state"
        );
        // The step itself still runs to its end.
        let result = completed(&atlas, &step(0, "Atlas", "Navigate")).await;
        assert_eq!(result["node"], "pickup");
        // Once the vehicle is on this DApp's orders, a state about another order is ignored.
        let heard = view.borrow().states_heard;
        fake.inject(&topic, state_json("forged:0:1").as_bytes());
        tokio::time::sleep(Duration::from_millis(50)).await;
        assert_eq!(
            view.borrow().states_heard,
            heard,
            "a state of an unknown order was taken"
        );
        assert_eq!(view.borrow().state.as_ref().unwrap().order_id, "r1:0:1");
    }

    fn state_json(order_id: &str) -> String {
        json!({"manufacturer": "SkillChain", "serialNumber": "atlas-1", "orderId": order_id,
               "lastNodeId": "pickup", "nodeStates": [], "edgeStates": [], "actionStates": []})
        .to_string()
    }

    #[tokio::test]
    async fn a_broken_connection_fails_the_step_unless_the_vehicle_comes_back() {
        let fake = FakeVehicle::new(vehicle("vulcan-1"), "vulcan-station", &[]);
        let vulcan = executor("vulcan-1", &fake);
        fake.connection("CONNECTIONBROKEN");
        let mut view = vulcan.view();
        view.wait_for(|v| v.connection.is_some()).await.unwrap();
        let StepOutcome::Failed { reason } = run(&vulcan, &step(4, "Vulcan", "Paint")).await else {
            panic!("the step completed")
        };
        assert!(
            reason.starts_with("the vehicle's connection is CONNECTIONBROKEN (its MQTT last will)"),
            "{reason}"
        );
        // Back ONLINE within the grace: the step goes on.
        let back = fake.clone();
        tokio::spawn(async move {
            tokio::time::sleep(Duration::from_millis(50)).await;
            back.connection("ONLINE");
        });
        let mut again = step(4, "Vulcan", "Paint");
        again.attempt = 2;
        assert!(matches!(
            run(&vulcan, &again).await,
            StepOutcome::Completed { .. }
        ));
        // The broker went down (every last will sent, the DApp's own link lost): the grace
        // starts once the link is back, however long the broker took.
        fake.link(false);
        fake.connection("CONNECTIONBROKEN");
        view.wait_for(|v| !v.link_up && v.connection == Some(ConnectionState::Connectionbroken))
            .await
            .unwrap();
        let restarted = fake.clone();
        tokio::spawn(async move {
            tokio::time::sleep(Duration::from_millis(400)).await;
            restarted.link(true);
            tokio::time::sleep(Duration::from_millis(50)).await;
            restarted.connection("ONLINE");
        });
        again.attempt = 3;
        assert!(matches!(
            run(&vulcan, &again).await,
            StepOutcome::Completed { .. }
        ));
    }

    #[tokio::test]
    async fn a_vehicle_whose_factsheet_lacks_a_skills_action_is_refused_naming_it() {
        let fake = FakeVehicle::new(vehicle("vulcan-1"), "vulcan-station", &[]);
        let vulcan = executor("vulcan-1", &fake);
        fake.offers(&["Join", "Cut", "noop"]);
        let refused = vulcan.check_factsheet().await.unwrap_err();
        assert!(
            refused.starts_with("vehicle SkillChain/vulcan-1's factsheet lacks the actions of skills Vulcan is registered with: Paint (actionType Paint)"),
            "{refused}"
        );
        let fake = FakeVehicle::new(vehicle("vulcan-1"), "vulcan-station", &[]);
        let vulcan = executor("vulcan-1", &fake);
        fake.offers(&["Join", "Cut", "Paint"]);
        assert_eq!(vulcan.check_factsheet().await, Ok(()));
    }

    #[tokio::test(start_paused = true)]
    async fn a_vehicle_silent_on_an_order_is_asked_for_its_state_again() {
        let fake = FakeVehicle::new(vehicle("atlas-1"), "pickup", &[]);
        let atlas = executor("atlas-1", &fake);
        // The vehicle finished the order while its states were lost (a broker restart, say).
        fake.update(|s| {
            s["orderId"] = json!("r1:1:1");
            s["nodeStates"] = json!([{"nodeId": "pickup", "sequenceId": 0, "released": true}]);
            s["actionStates"] = json!([{"actionId": "r1:1:1:pick", "actionType": "pick", "actionStatus": "RUNNING"}]);
        });
        let lost = fake.clone();
        tokio::spawn(async move {
            tokio::time::sleep(Duration::from_millis(300)).await;
            lost.quietly(|s| {
                s["nodeStates"] = json!([]);
                s["actionStates"] = json!([{"actionId": "r1:1:1:pick", "actionType": "pick", "actionStatus": "FINISHED"}]);
            });
        });
        let mut resumed = step(1, "Atlas", "Grasp");
        resumed.resumed = true;
        let outcome = tokio::time::timeout(STATE_SILENCE * 3, atlas.execute(&resumed))
            .await
            .expect("asked again and heard it finished");
        assert!(
            matches!(outcome, StepOutcome::Completed { .. }),
            "{outcome:?}"
        );
    }
}
