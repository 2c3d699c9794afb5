//! How far a vehicle's state has brought an order, and what a vehicle's factsheet lacks: the
//! pure judgements of the `vda5050` executor (module docs of [`super::executor`]), apart from
//! its I/O. A state about another order never finishes or fails this one; a refusal or a FAILED
//! action is told in the vehicle's own words.

use crate::vda5050::messages::{Action, ActionState, ActionStatus, Factsheet, Order, State};
use skillchain_plan::RobotType;
use skillchain_site::SiteMap;

/// Where the vehicle's current state stands for one order.
#[derive(Debug, Clone, PartialEq)]
pub enum Progress {
    /// Not there yet (or the state is about another order).
    Pending,
    /// Every action FINISHED, no node or edge left.
    Finished(Vec<ActionState>),
    /// An action FAILED, or the vehicle refused the order: why, in the vehicle's words.
    Failed(String),
}

/// How far `state` has brought `order` (module docs).
pub fn judge(order: &Order, state: &State) -> Progress {
    let actions: Vec<&Action> = order.nodes.iter().flat_map(|n| &n.actions).collect();
    let errors_about = |key: &str, value: &str| -> String {
        state
            .errors
            .iter()
            .filter(|e| e.refers_to(key, value))
            .map(|e| e.describe())
            .collect::<Vec<_>>()
            .join("; ")
    };
    if state.order_id == order.order_id {
        for action in &actions {
            let Some(s) = state
                .action_states
                .iter()
                .find(|s| s.action_id == action.action_id)
            else {
                continue;
            };
            if s.action_status == ActionStatus::Failed {
                let errors = errors_about("actionId", &action.action_id);
                return Progress::Failed(format!(
                    "the vehicle reported action {} ({}) FAILED: {}{}",
                    action.action_type,
                    action.action_id,
                    s.result_description
                        .as_deref()
                        .unwrap_or("no resultDescription"),
                    if errors.is_empty() {
                        String::new()
                    } else {
                        format!("; errors: {errors}")
                    }
                ));
            }
        }
    }
    let refusal = errors_about("orderId", &order.order_id);
    if !refusal.is_empty() {
        return Progress::Failed(format!(
            "the vehicle refused order {}: {refusal}",
            order.order_id
        ));
    }
    if state.order_id != order.order_id
        || !state.node_states.is_empty()
        || !state.edge_states.is_empty()
    {
        return Progress::Pending;
    }
    let mut finished = Vec::new();
    for action in &actions {
        match state
            .action_states
            .iter()
            .find(|s| s.action_id == action.action_id)
        {
            Some(s) if s.action_status == ActionStatus::Finished => finished.push(s.clone()),
            _ => return Progress::Pending,
        }
    }
    Progress::Finished(finished)
}

/// The skills of `robot_type` whose node action (as the site map gives it) `factsheet` does not
/// list, each as `Skill (actionType …)`.
pub fn lacking(site: &SiteMap, robot_type: &RobotType, factsheet: &Factsheet) -> Vec<String> {
    robot_type
        .skills
        .iter()
        .filter_map(|skill| {
            let step = skillchain_plan::Step::new(robot_type.name.clone(), skill.name.clone());
            let action_type = site.action(&step)?.action_type.as_deref()?;
            (!factsheet.can(action_type))
                .then(|| format!("{} (actionType {action_type})", skill.name))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vda5050::messages::{Header, VehicleId};
    use serde_json::json;

    #[test]
    fn a_refused_order_fails_with_the_vehicles_error() {
        let state: State = serde_json::from_value(
            json!({"manufacturer": "SkillChain", "serialNumber": "atlas-1",
            "orderId": "", "errors": [{"errorType": "noRouteError", "errorLevel": "WARNING",
            "errorDescription": "first node of new order not within deviation range",
            "errorReferences": [{"referenceKey": "orderId", "referenceValue": "r1:0:1"}]}]}),
        )
        .unwrap();
        let order = Order {
            header: Header::new(
                &VehicleId {
                    manufacturer: "SkillChain".into(),
                    serial_number: "atlas-1".into(),
                },
                0,
            ),
            order_id: "r1:0:1".into(),
            order_update_id: 0,
            nodes: Vec::new(),
            edges: Vec::new(),
        };
        assert_eq!(
            judge(&order, &state),
            Progress::Failed("the vehicle refused order r1:0:1: noRouteError: first node of new order not within deviation range".into())
        );
    }
}
