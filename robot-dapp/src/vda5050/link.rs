//! The seam to one vehicle: publish on its topics, hear what it publishes. [`MqttLink`] is the
//! real one (rumqttc, MQTT 3.1.1, TLS and username/password); `crate::vda5050::fake` is an
//! in-memory vehicle for the unit tests.

use crate::vda5050::messages::VehicleId;
use async_trait::async_trait;
use rumqttc::{AsyncClient, Event, MqttOptions, Packet, QoS, TlsConfiguration, Transport};
use std::path::Path;
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::{broadcast, watch};

/// A message heard from the broker, raw (see `messages::hear`).
#[derive(Debug, Clone)]
pub struct Inbound {
    pub topic: String,
    pub payload: Arc<[u8]>,
}

#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("cannot publish to the vehicle: {0}")]
pub struct LinkError(pub String);

#[async_trait]
pub trait VehicleLink: Send + Sync {
    /// Publishes `payload` on the vehicle's topic `topic` (`order`, `instantActions`), QoS 1.
    async fn publish(&self, topic: &str, payload: Vec<u8>) -> Result<(), LinkError>;
    /// Everything heard from now on.
    fn subscribe(&self) -> broadcast::Receiver<Inbound>;
    /// Whether this side's own connection to the broker is up, changing as it changes.
    fn connected(&self) -> watch::Receiver<bool>;
}

/// Where the broker is: `mqtt://HOST[:PORT]` (1883) or `mqtts://HOST[:PORT]` (8883, TLS).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BrokerUrl {
    pub host: String,
    pub port: u16,
    pub tls: bool,
}

impl std::str::FromStr for BrokerUrl {
    type Err = String;
    fn from_str(text: &str) -> Result<Self, String> {
        let (tls, rest) = if let Some(rest) = text.strip_prefix("mqtts://") {
            (true, rest)
        } else if let Some(rest) = text.strip_prefix("mqtt://") {
            (false, rest)
        } else {
            return Err(format!(
                "{text:?} is not mqtt://HOST[:PORT] or mqtts://HOST[:PORT]"
            ));
        };
        let rest = rest.trim_end_matches('/');
        let (host, port) = match rest.rsplit_once(':') {
            Some((host, port)) => (
                host,
                port.parse()
                    .map_err(|_| format!("{text:?}: {port:?} is not a port"))?,
            ),
            None => (rest, if tls { 8883 } else { 1883 }),
        };
        if host.is_empty() || host.contains('/') {
            return Err(format!("{text:?} names no host"));
        }
        Ok(BrokerUrl {
            host: host.to_string(),
            port,
            tls,
        })
    }
}

/// How to reach the broker.
#[derive(Debug, Clone)]
pub struct MqttConfig {
    pub url: BrokerUrl,
    /// Username and password, if the broker wants them.
    pub credentials: Option<(String, String)>,
    /// PEM file of the CA that signed the broker's certificate (mqtts).
    pub ca: Option<std::path::PathBuf>,
    pub client_id: String,
}

/// One MQTT connection per vehicle, reconnecting by itself; it subscribes to the vehicle's
/// `state`, `connection` and `factsheet` on every connect (a clean session each time).
pub struct MqttLink {
    client: AsyncClient,
    vehicle: VehicleId,
    inbound: broadcast::Sender<Inbound>,
    connected: watch::Receiver<bool>,
}

fn tls(ca: &Path) -> Result<TlsConfiguration, String> {
    use rustls::pki_types::{pem::PemObject, CertificateDer};
    // ring: the provider the workspace's other TLS clients already build (the post-quantum key
    // exchange it lacks is aws-lc-rs's, a second C toolchain dependency).
    #[allow(deprecated)]
    let _ = rustls::crypto::ring::default_provider().install_default();
    let mut roots = rustls::RootCertStore::empty();
    for cert in CertificateDer::pem_file_iter(ca).map_err(|e| format!("{}: {e}", ca.display()))? {
        let cert = cert.map_err(|e| format!("{}: {e}", ca.display()))?;
        roots
            .add(cert)
            .map_err(|e| format!("{}: {e}", ca.display()))?;
    }
    let config = rustls::ClientConfig::builder()
        .with_root_certificates(roots)
        .with_no_client_auth();
    Ok(TlsConfiguration::Rustls(Arc::new(config)))
}

impl MqttLink {
    /// Connects (in the background; it retries until the broker answers) to talk to `vehicle`.
    pub fn connect(config: &MqttConfig, vehicle: VehicleId) -> Result<Self, String> {
        let mut options = MqttOptions::new(&config.client_id, &config.url.host, config.url.port);
        options.set_keep_alive(Duration::from_secs(5));
        options.set_max_packet_size(1 << 20, 1 << 20);
        if let Some((user, password)) = &config.credentials {
            options.set_credentials(user, password);
        }
        if config.url.tls {
            let ca = config.ca.as_deref().ok_or_else(|| {
                "mqtts needs the broker's CA certificate (--mqtt-ca FILE)".to_string()
            })?;
            options.set_transport(Transport::tls_with_config(tls(ca)?));
        }
        let (client, mut events) = AsyncClient::new(options, 64);
        let (inbound, _) = broadcast::channel(256);
        let (up, connected) = watch::channel(false);
        let link = MqttLink {
            client: client.clone(),
            vehicle: vehicle.clone(),
            inbound: inbound.clone(),
            connected,
        };
        tokio::spawn(async move {
            let mut down_since: Option<std::time::Instant> = None;
            loop {
                match events.poll().await {
                    Ok(Event::Incoming(Packet::ConnAck(_))) => {
                        up.send_replace(true);
                        tracing::info!(
                            broker_down_ms =
                                down_since.take().map(|t| t.elapsed().as_millis() as u64),
                            "connected to the MQTT broker"
                        );
                        for topic in ["state", "connection", "factsheet"] {
                            if let Err(e) =
                                client.try_subscribe(vehicle.topic(topic), QoS::AtLeastOnce)
                            {
                                tracing::warn!(error = %e, topic, "cannot subscribe");
                            }
                        }
                    }
                    Ok(Event::Incoming(Packet::Publish(p))) => {
                        let _ = inbound.send(Inbound {
                            topic: p.topic,
                            payload: Arc::from(&p.payload[..]),
                        });
                    }
                    Ok(_) => {}
                    Err(e) => {
                        up.send_replace(false);
                        if down_since.is_none() {
                            tracing::warn!(error = %e, "MQTT connection lost; reconnecting");
                            down_since = Some(std::time::Instant::now());
                        }
                        tokio::time::sleep(Duration::from_millis(500)).await;
                    }
                }
            }
        });
        Ok(link)
    }
}

#[async_trait]
impl VehicleLink for MqttLink {
    async fn publish(&self, topic: &str, payload: Vec<u8>) -> Result<(), LinkError> {
        self.client
            .publish(self.vehicle.topic(topic), QoS::AtLeastOnce, false, payload)
            .await
            .map_err(|e| LinkError(e.to_string()))
    }

    fn subscribe(&self) -> broadcast::Receiver<Inbound> {
        self.inbound.subscribe()
    }

    fn connected(&self) -> watch::Receiver<bool> {
        self.connected.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn broker_urls_parse() {
        assert_eq!(
            "mqtt://127.0.0.1:18830".parse(),
            Ok(BrokerUrl {
                host: "127.0.0.1".into(),
                port: 18830,
                tls: false
            })
        );
        assert_eq!(
            "mqtts://broker.plant.example"
                .parse::<BrokerUrl>()
                .map(|u| (u.port, u.tls)),
            Ok((8883, true))
        );
        assert!("tcp://x:1".parse::<BrokerUrl>().is_err());
        assert!("mqtt://x:port".parse::<BrokerUrl>().is_err());
        assert!("mqtt://".parse::<BrokerUrl>().is_err());
    }
}
