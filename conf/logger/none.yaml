# Console only (W&B disabled).
mode: disabled
project: leggedrl
entity: null
group: null
tags: []
