-- Shared by the wrk scripts (reach.lua, soak.lua, tiles.lua): the thread bookkeeping their
-- `done` sums counters over and the RESULT line it prints, slippy-map tile numbers, and reach
-- queries around catalogue sites.
-- Loaded with `require` from the scripts' own folder (see the head of each script).
local M = {}

local threads = {}

-- A wrk `setup` that numbers the threads `first`, `first + 1`, ... (their global `id`) and
-- keeps them for `M.totals`.
function M.setup_from(first)
  local next_id = first
  return function(thread)
    thread:set("id", next_id)
    next_id = next_id + 1
    table.insert(threads, thread)
  end
end

-- The sum over the threads of each global counter named in `keys`.
function M.totals(keys)
  local t = {}
  for _, k in ipairs(keys) do t[k] = 0 end
  for _, th in ipairs(threads) do
    for _, k in ipairs(keys) do t[k] = t[k] + (th:get(k) or 0) end
  end
  return t
end

-- The RESULT line each script ends with: `head` (e.g. "mode=cached "), the requests, seconds
-- and their rate named `rate`, the latency percentiles `percentiles` and the maximum (ms), then
-- `counts` ({name, value} pairs, in order) and the socket errors.
function M.result(summary, latency, head, rate, percentiles, counts)
  local secs = summary.duration / 1e6
  local parts = { string.format("RESULT %srequests=%d seconds=%.1f %s=%.0f",
    head, summary.requests, secs, rate, summary.requests / secs) }
  for _, p in ipairs(percentiles) do
    table.insert(parts, string.format("p%d_ms=%.2f", p, latency:percentile(p) / 1000))
  end
  table.insert(parts, string.format("max_ms=%.2f", latency.max / 1000))
  for _, c in ipairs(counts) do table.insert(parts, string.format("%s=%d", c[1], c[2])) end
  local e = summary.errors
  table.insert(parts, string.format("socket_errors=%d", e.connect + e.read + e.write + e.timeout))
  io.write(table.concat(parts, " ") .. "\n")
end

-- The slippy-map tile x, y holding (lat, lon) at zoom z.
function M.tile_xy(lat, lon, z)
  local n = 2 ^ z
  local r = math.rad(lat)
  return math.floor((lon + 180) / 360 * n),
    math.floor((1 - math.log(math.tan(r) + 1 / math.cos(r)) / math.pi) / 2 * n)
end

-- A random position within ±0.1° lat, ±0.15° lon of a random one of `sites`, and its elevation.
function M.near_site(sites)
  local s = sites[math.random(#sites)]
  return s[1] + (math.random() - 0.5) * 0.2, s[2] + (math.random() - 0.5) * 0.3, s[3]
end

-- GET /v1/reach from (lat, lon, alt_m) at a random heading, the 5 nearest options.
function M.reach(lat, lon, alt_m, aircraft, wind)
  return wrk.format("GET", string.format(
    "/v1/reach?lat=%.5f&lon=%.5f&alt_m=%.0f&heading_deg=%d&aircraft=%s&%s&limit=5",
    lat, lon, alt_m, math.random(0, 359), aircraft, wind))
end

return M
