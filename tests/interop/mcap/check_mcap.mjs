#!/usr/bin/env node
// check_mcap.mjs LOG [--no-messages] [--max-messages N]
//
// An independent reader of MCAP logs (issue 8): reads LOG with Foxglove's @mcap/core (the
// indexed reader when the file has a valid footer and summary, the stream reader otherwise),
// checks the chunk CRCs, the summary CRC, the data section CRC (recomputed here with
// node:zlib's crc32), the Statistics against the messages actually read, and decodes every
// message of every Protobuf channel with protobufjs, building the type from the channel
// Schema's FileDescriptorSet (protobufjs/ext/descriptor, proto field names kept). Generic:
// any MCAP file, any Protobuf schema; "json" channels are parsed as JSON; other encodings are
// given as base64.
//
// Prints one JSON document to stdout:
//   { file, size, reader: "indexed"|"stream", complete, errors: [..], header: {profile, library},
//     checks: {summary_crc, data_section_crc, chunk_crcs, statistics},
//     statistics: {...} | null,
//     schemas: [{id, name, encoding}],
//     channels: [{id, topic, schema, schema_encoding, encoding, metadata, count}],
//     metadata: [{name, metadata}],
//     messages: [{channel, topic, sequence, log_time, publish_time, message | data | decode_error}] }
// 64-bit integers (times, int64 fields) are strings; bytes fields base64; enums by name;
// non-finite floats as "NaN" / "Infinity" / "-Infinity".
// Exit status: 0 the log is complete and every check passed; 1 it was read with errors or is
// incomplete (the JSON says what); 2 usage error or unreadable file.
//
// Run from the directory holding node_modules (the build tree copy, see CMakeLists.txt).

import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { decompress as zstdDecompress } from "fzstd";
import protobuf from "protobufjs";
import "protobufjs/ext/descriptor/index.js";
import { readFileSync } from "node:fs";
import { crc32 } from "node:zlib";

function usage(msg) {
  if (msg) process.stderr.write(`check_mcap: ${msg}\n`);
  process.stderr.write("usage: check_mcap.mjs LOG [--no-messages] [--max-messages N]\n");
  process.exit(2);
}

const args = process.argv.slice(2);
let file;
let withMessages = true;
let maxMessages = Infinity;
for (let i = 0; i < args.length; ++i) {
  const a = args[i];
  if (a === "--no-messages") withMessages = false;
  else if (a === "--max-messages") {
    maxMessages = Number(args[++i]);
    if (!Number.isInteger(maxMessages) || maxMessages < 0) usage("--max-messages needs N >= 0");
  } else if (a === "--help" || a === "-h") usage();
  else if (a.startsWith("--")) usage(`unknown option ${a}`);
  else if (file === undefined) file = a;
  else usage(`unexpected argument ${a}`);
}
if (file === undefined) usage("no LOG given");

let bytes;
try {
  bytes = readFileSync(file);
} catch (e) {
  process.stderr.write(`check_mcap: cannot read ${file}: ${e.message}\n`);
  process.exit(2);
}

const decompressHandlers = {
  zstd: (data, decompressedSize) =>
    zstdDecompress(data, new Uint8Array(Number(decompressedSize))),
};

const out = {
  file,
  size: bytes.length,
  reader: null,
  complete: false,
  errors: [],
  header: null,
  checks: { summary_crc: null, data_section_crc: null, chunk_crcs: null, statistics: null },
  statistics: null,
  schemas: [],
  channels: [],
  metadata: [],
  messages: [],
};

const big = (v) => (typeof v === "bigint" ? v.toString() : v);
const mapToObject = (m) => Object.fromEntries([...m.entries()].map(([k, v]) => [String(k), big(v)]));

// --- Schema -> decoder -----------------------------------------------------------------------
const schemasById = new Map();
const channelsById = new Map();
const decoders = new Map(); // channel id -> function(Uint8Array) -> object
const counts = new Map();

function decoderFor(channel) {
  if (decoders.has(channel.id)) return decoders.get(channel.id);
  let dec;
  const schema = schemasById.get(channel.schemaId);
  if (channel.messageEncoding === "protobuf") {
    if (!schema || schema.encoding !== "protobuf") {
      dec = () => {
        throw new Error(`channel ${channel.id} (${channel.topic}) is protobuf but has no protobuf schema`);
      };
    } else {
      try {
        const root = protobuf.Root.fromDescriptor(schema.data, { keepCase: true });
        const type = root.lookupType(schema.name);
        dec = (data) =>
          type.toObject(type.decode(data), {
            longs: String,
            enums: String,
            bytes: String,
            defaults: true,
            arrays: true,
            objects: true,
          });
      } catch (e) {
        const err = `schema ${schema.id} (${schema.name}) of channel ${channel.id} (${channel.topic}): ${e.message}`;
        out.errors.push(err);
        dec = () => {
          throw new Error(err);
        };
      }
    }
  } else if (channel.messageEncoding === "json") {
    const td = new TextDecoder();
    dec = (data) => JSON.parse(td.decode(data));
  } else {
    dec = null;
  }
  decoders.set(channel.id, dec);
  return dec;
}

function addSchema(s) {
  if (!schemasById.has(s.id)) schemasById.set(s.id, s);
}
function addChannel(c) {
  if (!channelsById.has(c.id)) channelsById.set(c.id, c);
}

let decodeErrors = 0;
function onMessage(m) {
  counts.set(m.channelId, (counts.get(m.channelId) ?? 0) + 1);
  // Every message is decoded (to check it), whether or not it is printed.
  const channel = channelsById.get(m.channelId);
  const rec = {
    channel: m.channelId,
    topic: channel ? channel.topic : null,
    sequence: m.sequence,
    log_time: big(m.logTime),
    publish_time: big(m.publishTime),
  };
  if (!channel) {
    rec.decode_error = `no Channel record for channel id ${m.channelId}`;
  } else {
    const dec = decoderFor(channel);
    if (dec === null) {
      rec.data = Buffer.from(m.data).toString("base64");
    } else {
      try {
        rec.message = dec(m.data);
      } catch (e) {
        rec.decode_error = e.message;
      }
    }
  }
  if (rec.decode_error !== undefined) {
    ++decodeErrors;
    if (decodeErrors <= 20) {
      out.errors.push(`message channel ${m.channelId} sequence ${m.sequence} log_time ${m.logTime}: ${rec.decode_error}`);
    }
  }
  if (withMessages && out.messages.length < maxMessages) out.messages.push(rec);
}

// --- Stream pass: every record in file order, chunk CRCs checked ---------------------------
// Returns { done, messages, dataEndCrc, error }.
function streamPass(deliver) {
  const reader = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  reader.append(bytes);
  let messages = 0;
  let dataEnd = null;
  try {
    for (let rec; (rec = reader.nextRecord()); ) {
      switch (rec.type) {
        case "Header":
          if (deliver) out.header = { profile: rec.profile, library: rec.library };
          break;
        case "Schema":
          if (deliver) addSchema(rec);
          break;
        case "Channel":
          if (deliver) addChannel(rec);
          break;
        case "Message":
          ++messages;
          if (deliver) onMessage(rec);
          break;
        case "Metadata":
          if (deliver) out.metadata.push({ name: rec.name, metadata: mapToObject(rec.metadata) });
          break;
        case "DataEnd":
          dataEnd = rec.dataSectionCrc;
          break;
        default:
          break;
      }
    }
  } catch (e) {
    return { done: false, messages, dataEnd, error: `stream reader: ${e.message}` };
  }
  if (!reader.done()) {
    return { done: false, messages, dataEnd, error: "stream reader: file ends inside a record or before the footer and trailing magic (torn or unclosed)" };
  }
  return { done: true, messages, dataEnd, error: null };
}

// --- Indexed pass ---------------------------------------------------------------------------
async function indexedReader() {
  const readable = {
    size: async () => BigInt(bytes.length),
    read: async (offset, length) => {
      const start = Number(offset);
      const end = start + Number(length);
      if (end > bytes.length) throw new Error(`read past end: ${start}+${length} > ${bytes.length}`);
      return new Uint8Array(bytes.buffer, bytes.byteOffset + start, Number(length));
    },
  };
  return McapIndexedReader.Initialize({ readable, decompressHandlers });
}

let indexed = null;
try {
  indexed = await indexedReader();
  out.checks.summary_crc = indexed.footer.summaryCrc === 0 ? "absent" : "ok";
} catch (e) {
  out.errors.push(`indexed reader: ${e.message}`);
  out.checks.summary_crc = /summary CRC/i.test(e.message) ? "mismatch" : "unreadable";
}

if (indexed) {
  out.reader = "indexed";
  out.header = { profile: indexed.header.profile, library: indexed.header.library };
  for (const s of indexed.schemasById.values()) addSchema(s);
  for (const c of indexed.channelsById.values()) addChannel(c);
  // Data section CRC: every byte from the start of the file up to the Data End record.
  const stored = indexed.dataSectionCrc;
  if (stored === undefined || stored === 0) {
    out.checks.data_section_crc = "absent";
  } else {
    const computed = crc32(bytes.subarray(0, Number(indexed.dataEndOffset))) >>> 0;
    out.checks.data_section_crc = computed === stored ? "ok" : "mismatch";
    if (computed !== stored) out.errors.push(`data section CRC mismatch: stored ${stored}, computed ${computed}`);
  }
  try {
    for await (const m of indexed.readMessages({ validateCrcs: true })) onMessage(m);
    for await (const md of indexed.readMetadata()) out.metadata.push({ name: md.name, metadata: mapToObject(md.metadata) });
    out.checks.chunk_crcs = "ok";
  } catch (e) {
    out.errors.push(`indexed reader: ${e.message}`);
    out.checks.chunk_crcs = /CRC/.test(e.message) ? "mismatch" : "unreadable";
  }
  // Every record once more in file order: the stream reader must agree.
  const s = streamPass(false);
  if (s.error) out.errors.push(s.error);
  const total = [...counts.values()].reduce((a, b) => a + b, 0);
  if (s.messages !== total) out.errors.push(`stream reader read ${s.messages} messages, indexed reader ${total}`);
} else {
  out.reader = "stream";
  const s = streamPass(true);
  if (s.error) {
    out.errors.push(s.error);
    if (/CRC/.test(s.error)) out.checks.chunk_crcs = "mismatch";
  } else {
    out.checks.chunk_crcs = "ok";
  }
}

if (indexed && indexed.statistics) {
  const st = indexed.statistics;
  out.statistics = {
    message_count: big(st.messageCount),
    schema_count: st.schemaCount,
    channel_count: st.channelCount,
    attachment_count: st.attachmentCount,
    metadata_count: st.metadataCount,
    chunk_count: st.chunkCount,
    message_start_time: big(st.messageStartTime),
    message_end_time: big(st.messageEndTime),
    channel_message_counts: mapToObject(st.channelMessageCounts),
  };
  const bad = [];
  const total = [...counts.values()].reduce((a, b) => a + b, 0);
  if (BigInt(total) !== st.messageCount) bad.push(`message_count ${st.messageCount}, read ${total}`);
  if (st.channelCount !== channelsById.size) bad.push(`channel_count ${st.channelCount}, found ${channelsById.size}`);
  if (st.schemaCount !== schemasById.size) bad.push(`schema_count ${st.schemaCount}, found ${schemasById.size}`);
  if (st.chunkCount !== indexed.chunkIndexes.length) bad.push(`chunk_count ${st.chunkCount}, ${indexed.chunkIndexes.length} chunk indexes`);
  if (st.metadataCount !== indexed.metadataIndexes.length) bad.push(`metadata_count ${st.metadataCount}, ${indexed.metadataIndexes.length} metadata indexes`);
  for (const [id, n] of st.channelMessageCounts) {
    if (BigInt(counts.get(id) ?? 0) !== n) bad.push(`channel ${id}: ${n} in the statistics, read ${counts.get(id) ?? 0}`);
  }
  out.checks.statistics = bad.length === 0 ? "ok" : "mismatch";
  for (const b of bad) out.errors.push(`statistics: ${b}`);
} else {
  out.checks.statistics = "absent";
}

for (const s of [...schemasById.values()].sort((a, b) => a.id - b.id)) {
  out.schemas.push({ id: s.id, name: s.name, encoding: s.encoding });
}
for (const c of [...channelsById.values()].sort((a, b) => a.id - b.id)) {
  const s = schemasById.get(c.schemaId);
  out.channels.push({
    id: c.id,
    topic: c.topic,
    schema: s ? s.name : null,
    schema_encoding: s ? s.encoding : null,
    encoding: c.messageEncoding,
    metadata: mapToObject(c.metadata),
    count: counts.get(c.id) ?? 0,
  });
}
if (decodeErrors > 20) out.errors.push(`... ${decodeErrors - 20} more decode errors`);
out.complete = indexed !== null && out.errors.length === 0;

const replacer = (_k, v) => {
  if (typeof v === "bigint") return v.toString();
  if (typeof v === "number" && !Number.isFinite(v)) return String(v);
  return v;
};
process.stdout.write(JSON.stringify(out, replacer) + "\n");
process.exitCode = out.complete ? 0 : 1;
