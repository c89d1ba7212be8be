#!/usr/bin/env bash
# The navigation-v2 reproduction (issue #25): the same sweeps as navigation-v1's script. The
# paper-level v2 set is 9.1 short of the paper's ITR (issue #25): rebuild it first, before the
# dgcrl/itr/etr sweeps.
V=2 exec bash "$(dirname "$0")/../navigation-v1/campaign.sh"
