backend: sim
loop:
  period_us: 5000
