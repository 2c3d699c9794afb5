//! The providers' prompt follows the on-ledger catalog (`planner.GetCatalog`): a robot type the
//! fleet admin registers at the peer CLI is named in the very next prompt, and the plan the
//! stand-ins make from that prompt puts the new robot to work.

use skillchain_api::planner;
use skillchain_api::PLANNER_CHAINCODE;
use skillchain_live::pipeline::{finished_job, request, submit, Pipeline};
use skillchain_live::LiveNetwork;
use std::time::Duration;

/// Atlas brings each of the two plates.
const TWO_FETCHES: &str = "Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit;Atlas:Navigate;Atlas:Grasp;Atlas:Navigate;Atlas:Deposit";

#[tokio::test]
async fn a_robot_type_registered_at_the_peer_cli_is_in_the_next_prompt_and_plan() {
    let net = LiveNetwork::get();
    Pipeline::register_providers(&net).await;
    if !net.connection_path("fleet", "welder-1").exists() {
        net.network_sh(&[
            "enroll",
            "fleet",
            "welder-1",
            "client",
            "skillchain.role=robot,skillchain.robot=welder-1",
        ]);
    }
    let mut pipeline = Pipeline::start(&net, &[]).await;
    let user = net.client("users", "user1").await;

    // Before: the stand-ins weld with the paper's Vulcan (its Join skill), one fetch per plate.
    let before = submit(&user, "Weld these two plates").await;
    let job = finished_job(&user, &before, Duration::from_secs(60), &pipeline.logs()).await;
    assert_eq!(job["plan"], format!("{TWO_FETCHES};Vulcan:Join"));

    net.peer_invoke(("fleet", "admin"), (PLANNER_CHAINCODE, planner::REGISTER_ROBOT, &[
            "welder-1",
            "Welder",
            r#"{"role":"Welding robot","skills":[{"name":"Weld","parameter":"Seam","description":"joins two parts with a seam"}]}"#,
        ]))
    .expect("the fleet admin registers a Welder at the peer CLI");
    let welder = pipeline.robot(&net, "welder-1", &[]);
    pipeline.robots.push(welder);
    let catalog = net
        .peer_query(
            ("users", "user1"),
            (PLANNER_CHAINCODE, planner::GET_CATALOG, &[]),
        )
        .unwrap();
    assert!(
        catalog.to_string().contains("\"Welder\""),
        "GetCatalog: {catalog}"
    );

    let after = submit(&user, "Weld these two plates").await;
    let job = finished_job(&user, &after, Duration::from_secs(60), &pipeline.logs()).await;
    // The Welder's own skill name outranks the Join phrase "weld" of the paper's catalog.
    assert_eq!(job["plan"], format!("{TWO_FETCHES};Welder:Weld"));
    let weld = &job["steps"][8];
    assert_eq!(weld["robotId"], "welder-1", "{job}");
    let request = request(&user, &after).await;
    assert_ne!(request["winner"], "mistral", "{request}");
    pipeline.stop();
}
