#!/usr/bin/env node
// write_mcap.mjs OUT [--no-chunks]: writes a deterministic MCAP log with Foxglove's
// @mcap/core McapWriter, for the reverse interop check (alongside::mcap::Reader reads what an
// independent writer wrote; tests/interop/mcap/mcap_interop_test.cc):
//   schema "interop.Json" (jsonschema), channel "/interop/json" (json, that schema) and
//   "/interop/raw" (no schema), metadata "interop" {k: v}, one attachment, and 500 messages:
//   message i on "/interop/json" when i is even, else "/interop/raw"; sequence i;
//   log_time 1e9 + i * 1e6 ns; publish_time log_time - 1; data the text {"i":i}.
// Chunked (2 KiB chunks, uncompressed, schemas and channels repeated in chunks) unless
// --no-chunks (messages as standalone records).
import { McapWriter } from "@mcap/core";
import { openSync, writeSync, closeSync } from "node:fs";

const [out, flag] = process.argv.slice(2);
if (!out || (flag !== undefined && flag !== "--no-chunks")) {
  process.stderr.write("usage: write_mcap.mjs OUT [--no-chunks]\n");
  process.exit(2);
}
const fd = openSync(out, "w");
let position = 0n;
const writable = {
  position: () => position,
  write: async (buffer) => {
    writeSync(fd, buffer);
    position += BigInt(buffer.byteLength);
  },
};
const writer = new McapWriter({ writable, useChunks: flag !== "--no-chunks", chunkSize: 2048 });
await writer.start({ profile: "", library: "mcap-core-interop" });
const enc = new TextEncoder();
const schemaId = await writer.registerSchema({
  name: "interop.Json",
  encoding: "jsonschema",
  data: enc.encode('{"type":"object"}'),
});
const json = await writer.registerChannel({
  schemaId,
  topic: "/interop/json",
  messageEncoding: "json",
  metadata: new Map([["note", "mcap-core"]]),
});
const raw = await writer.registerChannel({
  schemaId: 0,
  topic: "/interop/raw",
  messageEncoding: "application/octet-stream",
  metadata: new Map(),
});
await writer.addMetadata({ name: "interop", metadata: new Map([["k", "v"]]) });
await writer.addAttachment({
  name: "notes.txt",
  logTime: 1n,
  createTime: 1n,
  mediaType: "text/plain",
  data: enc.encode("an attachment the reader skips"),
});
for (let i = 0; i < 500; ++i) {
  const t = 1000000000n + BigInt(i) * 1000000n;
  await writer.addMessage({
    channelId: i % 2 === 0 ? json : raw,
    sequence: i,
    logTime: t,
    publishTime: t - 1n,
    data: enc.encode(`{"i":${i}}`),
  });
}
await writer.end();
closeSync(fd);
