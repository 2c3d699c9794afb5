// The catalog's site map as the harness and the broker script read it (crates/site/src/lib.rs is the
// authority; this only reads what it needs).
"use strict";
const fs = require("fs");

function loadSite(catalogPath) {
  const catalog = JSON.parse(fs.readFileSync(catalogPath, "utf8"));
  const site = catalog.siteMap;
  if (!site) throw new Error(`${catalogPath} has no siteMap section`);
  const typeOf = {};
  for (const type of catalog.robotTypes) for (const id of type.instances || []) typeOf[id] = type;
  return { catalog, site, typeOf };
}

/// The MQTT topic prefix of a vehicle, as VDA 5050 2.0 names it.
function topicPrefix(vehicle) {
  return `uagv/v2/${vehicle.manufacturer}/${vehicle.serialNumber}`;
}

module.exports = { loadSite, topicPrefix };
