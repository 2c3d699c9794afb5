//! What a person's command does when its submission does not commit, over the in-memory channel
//! with the real contracts and a queue of the gateway's failures: submitted again while it
//! certainly did not commit (a read conflict, a failed endorsement), said with what to do when
//! it may have.

use skillchain_api::oracle;
use skillchain_client::memory::Fault;
use skillchain_client::{ErrorKind, Stage};
use skillchain_commands::commands::{LedgerCommands, Submission};
use skillchain_testkit::*;

/// A submission invalidated by a read conflict (a requester's SubmitIntent beside the planning
/// of its own earlier requests) is submitted again for the person: one request, no error; five
/// conflicts in a row are said, with what to do.
#[tokio::test]
async fn a_submission_that_lost_a_read_race_is_submitted_again() {
    let net = Net::new().await;
    let (channel, ledger) = net.faulty_ledger(user());
    let commands = LedgerCommands::new(ledger);
    let conflict = || Fault::fail(Stage::Commit, ErrorKind::Conflict, "PHANTOM_READ_CONFLICT");
    channel.fault_next(&[oracle::SUBMIT_INTENT], [conflict(), conflict()]);
    let id = commands
        .submit("weld the plates", Submission::Run)
        .await
        .unwrap();
    let listed = net
        .query("oracle", oracle::LIST_REQUESTS, &["PENDING", "", ""])
        .await;
    assert_eq!(listed["items"].as_array().unwrap().len(), 1, "{listed}");
    assert_eq!(listed["items"][0]["id"], id.as_str());
    channel.fault_next(&[oracle::SUBMIT_INTENT], (0..5).map(|_| conflict()));
    let e = commands
        .submit("weld the plates", Submission::Run)
        .await
        .unwrap_err();
    assert!(
        e.to_string()
            .contains("did not commit, 5 times; run the command again"),
        "{e}"
    );
}

/// A transient failure says whether the command may have committed. One during the
/// endorsement ordered nothing: it is submitted again for the person, and said (with "run the
/// command again") only when every try failed so. One after the orderers had it may have
/// committed: it is said at once, with "look before submitting again", and never resubmitted.
#[tokio::test]
async fn a_transient_failure_is_retried_only_when_nothing_was_ordered() {
    let net = Net::new().await;
    let (channel, ledger) = net.faulty_ledger(user());
    let commands = LedgerCommands::new(ledger);
    let unavailable = |stage| Fault::fail(stage, ErrorKind::Transient, "peer unavailable");
    channel.fault_next(&[oracle::SUBMIT_INTENT], [unavailable(Stage::Endorse)]);
    commands
        .submit("weld the plates", Submission::Run)
        .await
        .expect("submitted again after a failed endorsement");
    let cases = [
        (
            5,
            Stage::Endorse,
            "nothing was ordered, 5 times; run the command again",
        ),
        (
            1,
            Stage::Submit,
            "may have committed anyway; look before submitting again",
        ),
        (
            1,
            Stage::CommitStatus,
            "may have committed anyway; look before submitting again",
        ),
    ];
    for (faults, stage, advice) in cases {
        channel.fault_next(
            &[oracle::SUBMIT_INTENT],
            (0..faults).map(|_| unavailable(stage)),
        );
        let e = commands
            .submit("weld the plates", Submission::Run)
            .await
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("cannot reach the ledger: "), "{e}");
        assert!(
            e.contains("peer unavailable") && e.contains(advice),
            "{stage:?}: {e}"
        );
    }
    let listed = net
        .query("oracle", oracle::LIST_REQUESTS, &["PENDING", "", ""])
        .await;
    assert_eq!(listed["items"].as_array().unwrap().len(), 1, "{listed}");
}
