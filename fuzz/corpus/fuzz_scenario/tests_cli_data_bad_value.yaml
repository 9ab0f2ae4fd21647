name: bad_value
ots:
  latency_ms: fast
