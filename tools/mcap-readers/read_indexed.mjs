#!/usr/bin/env node
// Reads an MCAP log the way Foxglove and Lichtblick do: @mcap/core's McapIndexedReader
// (summary, chunk indexes, message indexes) over @mcap/nodejs' FileHandleReadable, zstd
// and lz4 chunks decompressed by @mcap/support's loadDecompressHandlers. Every message
// is read with readMessages() (chunk CRCs checked); prints one JSON object:
//   {"reader": "...", "chunks": N, "channels": {TOPIC: MESSAGES, ...}}
// with every channel of the summary, 0 for one without messages. Exit status 1, and the
// reader's own error on stderr, when the file cannot be read to its end.
//
// Usage: node read_indexed.mjs LOG.mcap

import { open, readFile } from "node:fs/promises";

import { McapIndexedReader } from "@mcap/core";
import { FileHandleReadable } from "@mcap/nodejs";
import { loadDecompressHandlers } from "@mcap/support";

async function version(pkg) {
  const url = new URL(`./node_modules/${pkg}/package.json`, import.meta.url);
  try {
    return JSON.parse(await readFile(url, "utf8")).version;
  } catch {
    return "?";
  }
}

async function main(argv) {
  if (argv.length !== 1) {
    console.error("usage: node read_indexed.mjs LOG.mcap");
    return 2;
  }
  const path = argv[0];
  const decompressHandlers = await loadDecompressHandlers();
  const handle = await open(path, "r");
  try {
    const reader = await McapIndexedReader.Initialize({
      readable: new FileHandleReadable(handle),
      decompressHandlers,
    });
    const counts = new Map();
    for (const channel of reader.channelsById.values()) {
      counts.set(channel.topic, 0);
    }
    let previousTime = -1n;
    for await (const message of reader.readMessages({ validateCrcs: true })) {
      const channel = reader.channelsById.get(message.channelId);
      if (channel === undefined) {
        throw new Error(`a message on channel ${message.channelId}, which the summary does not declare`);
      }
      if (message.logTime < previousTime) {
        throw new Error(
          `readMessages() went back in time: ${message.logTime} ns after ${previousTime} ns (${channel.topic})`,
        );
      }
      previousTime = message.logTime;
      counts.set(channel.topic, (counts.get(channel.topic) ?? 0) + 1);
    }
    const channels = Object.fromEntries([...counts.entries()].sort(([a], [b]) => (a < b ? -1 : a > b ? 1 : 0)));
    const out = {
      reader: `@mcap/core ${await version("@mcap/core")} McapIndexedReader.readMessages()`,
      chunks: reader.chunkIndexes.length,
      channels,
    };
    console.log(JSON.stringify(out, null, 2));
    return 0;
  } finally {
    await handle.close();
  }
}

try {
  process.exitCode = await main(process.argv.slice(2));
} catch (e) {
  console.error(`error: @mcap/core: ${process.argv[2]}: ${e instanceof Error ? e.message : String(e)}`);
  process.exitCode = 1;
}
