//! Every org's programs where the network puts them, and the pipeline across them: on hosts
//! (`network.sh up --hosts`, which tests/run runs this on) the oracle daemon runs in the oracle
//! org's host's network namespace and each robot DApp in the fleet's, reaching the peers by host
//! name over the hosts' bridge; on loopback all of them run here. The 30 SkillChain-RTD intents
//! (on loopback three) are planned with their ground truth and executed to the end, each once,
//! each step once.

use skillchain_live::pipeline::{executed_once, submit, tasks, Pipeline};
use skillchain_live::LiveNetwork;
use std::os::unix::fs::MetadataExt;
use std::time::Duration;

/// Every intent of SkillChain-RTD on hosts; on loopback, where pipeline.rs runs them, three.
const INTENTS_ON_HOSTS: usize = 30;
const INTENTS_ON_LOOPBACK: usize = 3;

/// The network namespace of process `pid`, as the inode of its nsfs file, once it is `want`
/// (a child started as `ip netns exec HOST PROGRAM` enters HOST first), or after 5 s.
fn netns_of(pid: u32, want: u64) -> u64 {
    let read = || {
        std::fs::metadata(format!("/proc/{pid}/ns/net"))
            .unwrap_or_else(|e| panic!("the network namespace of {pid}: {e}"))
            .ino()
    };
    for _ in 0..100 {
        if read() == want {
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    read()
}

/// What process `pid` runs, for a failure message.
fn cmdline(pid: u32) -> String {
    std::fs::read(format!("/proc/{pid}/cmdline"))
        .map(|b| String::from_utf8_lossy(&b).replace('\0', " "))
        .unwrap_or_default()
}

/// The namespace `host` names (`ip netns add` keeps it at /run/netns/HOST), or this process's.
fn netns_named(host: Option<&str>) -> u64 {
    match host {
        Some(host) => std::fs::metadata(format!("/run/netns/{host}"))
            .unwrap_or_else(|e| panic!("no namespace of host {host}: {e}"))
            .ino(),
        None => std::fs::metadata("/proc/self/ns/net")
            .expect("this process's network namespace")
            .ino(),
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn intents_are_planned_and_executed_with_each_org_on_its_own_host() {
    let net = LiveNetwork::get();
    let (oracle_host, fleet_host) = (net.host_of("oracle"), net.host_of("fleet"));
    assert_eq!(
        oracle_host.is_some(),
        fleet_host.is_some(),
        "org-hosts names some orgs' hosts only"
    );
    Pipeline::register_providers(&net).await;
    let mut pipeline = Pipeline::start(&net, &[]).await;
    let daemon = &pipeline.daemons[0];
    let want = netns_named(oracle_host.as_deref());
    assert_eq!(
        netns_of(daemon.pid(), want),
        want,
        "the daemon ({}) is not on the oracle org's host {oracle_host:?}: {}",
        cmdline(daemon.pid()),
        daemon.log_text()
    );
    let want = netns_named(fleet_host.as_deref());
    for robot in &pipeline.robots {
        assert_eq!(
            netns_of(robot.pid(), want),
            want,
            "{} ({}) is not on the fleet's host {fleet_host:?}",
            robot.name,
            cmdline(robot.pid())
        );
    }
    if let (Some(oracle), Some(fleet)) = (&oracle_host, &fleet_host) {
        assert_ne!(oracle, fleet, "the oracle org and the fleet share a host");
        println!("the daemon runs on {oracle}, the robot DApps on {fleet}");
    }

    let user = net.client("users", "user1").await;
    let work = tasks(if oracle_host.is_some() {
        INTENTS_ON_HOSTS
    } else {
        INTENTS_ON_LOOPBACK
    });
    let mut ids = Vec::new();
    for (intent, _) in &work {
        ids.push(submit(&user, intent).await);
    }
    executed_once(&user, &ids, &work, &pipeline.logs()).await;
    pipeline.stop();
}
