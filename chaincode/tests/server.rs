//! The CCaaS server process as a peer meets it: it stops on SIGTERM even while a peer holds its
//! chaincode stream open (fabric-shim 0.1.1's own shutdown waits for those streams forever).

use fabric_shim::protos::peer::chaincode_client::ChaincodeClient;
use fabric_shim::protos::peer::ChaincodeMessage;
use skillchain_chaincode::fabric::SHUTDOWN_GRACE;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

#[tokio::test]
async fn sigterm_stops_the_server_while_a_peer_stream_is_open() {
    let port = free_port();
    let mut server = Command::new(env!("CARGO_BIN_EXE_planner-chaincode"))
        .env("CORE_CHAINCODE_ID_NAME", "planner_test:00")
        .env("CHAINCODE_SERVER_ADDRESS", format!("127.0.0.1:{port}"))
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let endpoint = format!("http://127.0.0.1:{port}");
    let mut client = loop {
        match tonic_014::transport::Endpoint::from_shared(endpoint.clone())
            .unwrap()
            .connect()
            .await
        {
            Ok(channel) => break ChaincodeClient::new(channel),
            Err(_) if server.try_wait().unwrap().is_none() => {
                tokio::time::sleep(Duration::from_millis(50)).await
            }
            Err(e) => panic!("the server exited before listening: {e}"),
        }
    };
    // A peer's stream: opened and never closed by the client side.
    let (_keep_open, outbound) = tokio::sync::mpsc::channel::<ChaincodeMessage>(1);
    let _inbound = client
        .connect(tokio_stream::wrappers::ReceiverStream::new(outbound))
        .await
        .expect("the server accepts a chaincode stream");

    let asked = Instant::now();
    let term = Command::new("kill")
        .args(["-TERM", &server.id().to_string()])
        .status()
        .unwrap();
    assert!(term.success());
    let limit = SHUTDOWN_GRACE + Duration::from_secs(3);
    let status = loop {
        if let Some(status) = server.try_wait().unwrap() {
            break status;
        }
        if asked.elapsed() > limit {
            server.kill().unwrap();
            panic!("the chaincode server was still running {limit:?} after SIGTERM");
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    };
    assert!(status.success(), "exit status {status}");
}
