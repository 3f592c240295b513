# Defaults of the tvc_bags nodes (ros2 run tvc_bags record|play read their
# options from the command line; a launch file can pass this file instead).
recorder:
  ros__parameters:
    output: ''                 # bag directory to create (required)
    all_topics: false
    topics: ['']               # topics to record; relative names resolve in the namespace
    regex: ''
    exclude_regex: ''
    include_hidden_topics: false
    max_bag_size: 0            # B, 0: no split
    max_bag_duration: 0.0      # s, 0: no split
    compression: zstd          # zstd | lz4 | none (MCAP chunk compression)
    chunk_size: 786432         # B uncompressed; a SIGKILL loses at most one chunk
    polling_interval: 0.1      # s, topic discovery period
player:
  ros__parameters:
    bag: ''                    # bag directory or .mcap file (required)
    rate: 1.0
    start_offset: 0.0          # s into the bag
    loop: false
    topics: ['']               # play only these (all when empty)
    remap: ['']                # from:=to
    clock_rate: 0.0            # Hz of /clock, 0: off
    start_paused: false
    delay: 0.0                 # s before playing
