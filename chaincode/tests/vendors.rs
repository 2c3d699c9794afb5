//! Two robot vendors on one channel (`network.sh org add fleet2`, Fleet2MSP admitted to the
//! roster): Fleet2MSP's admin registers robots of its own, the planner gives them steps like the
//! fleet's, and neither vendor's admin or robot identities can act for the other's robots — not
//! even a Fleet2MSP robot certificate that names a FleetMSP robot in its skillchain.robot
//! attribute. (Who may register instances of whose robot type: chaincode/tests/roster.rs.)

mod common;

use common::*;

#[tokio::test]
async fn a_second_vendor_registers_its_own_robots_and_they_get_steps() {
    let n = Net::two_vendors().await;
    n.register_robot(&fleet2_admin(), "forge-1", "Atlas").await;
    let forge = n.robot("forge-1").await;
    assert_eq!(forge["org"], "Fleet2MSP", "{forge}");
    assert_eq!(n.robot("atlas-1").await["org"], "FleetMSP");

    // The fleet's two Atlas robots out of service: the Atlas step goes to fleet2's.
    for atlas in ["atlas-1", "atlas-2"] {
        n.set_availability(&fleet_admin(), atlas, "false").await;
    }
    let (id, _) = n.planned("Atlas:Navigate").await;
    assert_eq!(n.assignee(&id, 0).await, "forge-1");
    // The fleet's robot of the same name in a FleetMSP certificate is not forge-1.
    n.refused(
        "planner",
        &robot("forge-1"),
        "CompleteTask",
        &[&id, "0", r#"{"ok":true}"#],
        "caller forge-1-identity@FleetMSP is not of Fleet2MSP, the org of robot forge-1",
    )
    .await;
    n.ok(
        "planner",
        &fleet2_robot("forge-1"),
        "CompleteTask",
        &[&id, "0", r#"{"ok":true}"#],
    )
    .await;
    assert_eq!(n.job(&id).await["status"], "COMPLETED");
}

#[tokio::test]
async fn a_vendor_cannot_touch_the_other_vendors_robots() {
    let n = Net::two_vendors().await;
    let expected =
        "is not of FleetMSP, the org of robot atlas-1; only FleetMSP's admin and robots may";
    // Re-registering would make atlas-1 fleet2's (or change its type).
    n.refused(
        "planner",
        &fleet2_admin(),
        "RegisterRobot",
        &["atlas-1", "Atlas", &skills_json("Atlas")],
        &format!("{expected} re-register it"),
    )
    .await;
    n.refused(
        "planner",
        &fleet2_admin(),
        "SetRobotAvailability",
        &["atlas-1", "false"],
        &format!("{expected} change its availability"),
    )
    .await;
    // A Fleet2MSP certificate whose skillchain.robot names the fleet's robot.
    let impostor = fleet2_robot("atlas-1");
    n.refused(
        "planner",
        &impostor,
        "SetRobotAvailability",
        &["atlas-1", "false"],
        &format!("{expected} change its availability"),
    )
    .await;
    let (id, _) = n.planned("Atlas:Navigate").await;
    assert_eq!(n.assignee(&id, 0).await, "atlas-1");
    n.refused(
        "planner",
        &impostor,
        "CompleteTask",
        &[&id, "0", r#"{"ok":true}"#],
        &format!("{expected} complete a task"),
    )
    .await;
    // The fleet's admin is no more fleet2's: the rule holds both ways.
    n.register_robot(&fleet2_admin(), "forge-1", "Atlas").await;
    n.refused(
        "planner",
        &fleet_admin(),
        "SetRobotAvailability",
        &["forge-1", "false"],
        "caller fleet-admin@FleetMSP is not of Fleet2MSP, the org of robot forge-1",
    )
    .await;
    // The channel-wide fleet settings stay with FleetMSP's admin.
    n.refused(
        "planner",
        &fleet2_admin(),
        "SetPlanLimit",
        &["3"],
        "only an admin of FleetMSP may set the plan-length limit",
    )
    .await;
}
