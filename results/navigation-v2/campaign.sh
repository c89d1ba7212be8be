#!/usr/bin/env bash
# The navigation-v2 reproduction (issue #25): the same sweeps as navigation-v1's script, from the
# paper-level v2 set (built under the default noise scale, absolute: E = 30, K = 50, ITR AP -7.94
# against the paper's -8.07; results/README.md, "Initial demonstration sets").
V=2 exec bash "$(dirname "$0")/../navigation-v1/campaign.sh"
