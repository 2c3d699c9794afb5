// The observer: records every order and instantActions message anyone publishes to the fleet and
// checks each against the VDA 5050 2.0 JSON schemas, twice: the schema files vda-5050-cli ships
// (with Ajv) and vda-5050-lib's validators (generated from them, what its vehicles check).
// One JSON line per message on stdout: {"topic", "at" (ms since the epoch, when heard), "valid",
// "error"?, "message"}; the vehicles' state and connection messages too, as {"topic", "at",
// "vehicle": {orderId, driving, nodes (how many left), actions (their statuses)}} (for the
// benchmark's timings and message counts).
//   node observe.js --broker mqtt://127.0.0.1:PORT --credentials FILE
// Also the field's bad input, on a vehicle's own topics with that vehicle's credentials:
//   node observe.js --broker … --credentials FILE --inject ROBOT_TOPIC_PREFIX --as USER --payload TEXT
"use strict";
const fs = require("fs");
const mqtt = require("mqtt");
const path = require("path");
const Ajv = require("ajv");
const addFormats = require("ajv-formats");
const lib = require("vda-5050-lib/common/vda-5050-validators-2.0");

const schemas = path.join(path.dirname(require.resolve("vda-5050-cli/package.json")), "schema", "v2.0");
const ajv = new Ajv({ strict: false, allErrors: true });
addFormats(ajv);
for (const file of fs.readdirSync(schemas)) ajv.addSchema(JSON.parse(fs.readFileSync(path.join(schemas, file), "utf8")));
const schemaOf = id => ajv.getSchema(`http://vda-5050-schema.org/v2.0/${id}.schema.json`);
const validators = {
  order: [schemaOf("order"), lib.validateOrder],
  instantActions: [schemaOf("instant-actions"), lib.validateInstantActions],
};

const opts = {};
for (let i = 2; i < process.argv.length; i += 2) opts[process.argv[i].replace(/^--/, "")] = process.argv[i + 1];
const credentials = JSON.parse(fs.readFileSync(opts.credentials, "utf8"));
const user = opts.as || "observer";
const client = mqtt.connect(opts.broker, { username: user, password: credentials[user], reconnectPeriod: 500 });

if (opts.inject) {
  client.on("connect", () => {
    client.publish(opts.inject, opts.payload, { qos: 1 }, err => {
      if (err) { console.error(`inject: ${err}`); process.exit(1); }
      client.end(false, () => process.exit(0));
    });
  });
} else {
  client.on("connect", () => {
    const topics = ["order", "instantActions", "state", "connection"].map(t => `uagv/v2/+/+/${t}`);
    client.subscribe(topics, { qos: 1 }, err => {
      if (err) { console.error(`observe: ${err}`); process.exit(1); }
      console.log(JSON.stringify({ ready: true }));
    });
  });
  client.on("message", (topic, payload) => {
    const at = Date.now();
    if (topic.endsWith("/state") || topic.endsWith("/connection")) {
      let vehicle;
      try {
        const m = JSON.parse(payload.toString("utf8"));
        vehicle = {
          orderId: m.orderId,
          driving: m.driving,
          nodes: (m.nodeStates || []).length,
          actions: (m.actionStates || []).map(a => a.actionStatus),
          connectionState: m.connectionState,
        };
      } catch (e) {
        vehicle = { error: String(e) };
      }
      console.log(JSON.stringify({ topic, at, vehicle }));
      return;
    }
    let message, valid, error;
    try {
      message = JSON.parse(payload.toString("utf8"));
      const checks = validators[topic.endsWith("/order") ? "order" : "instantActions"];
      const failed = checks.find(validate => !validate(message));
      valid = !failed;
      if (failed) error = JSON.stringify(failed.errors);
    } catch (e) {
      valid = false;
      error = String(e);
    }
    console.log(JSON.stringify({ topic, at, valid, error, message }));
  });
}
for (const signal of ["SIGTERM", "SIGINT"]) process.on(signal, () => client.end(true, () => process.exit(0)));
