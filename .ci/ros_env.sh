# shellcheck shell=bash
# Source this file: DDS discovery on loopback only, and a ROS domain of this run's own
# (kept when the caller already chose one). Domain IDs 1..100 keep DDS ports below the Linux
# ephemeral range.
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$((1 + $$ % 100))}"
