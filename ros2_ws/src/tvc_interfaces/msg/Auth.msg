# Authentication of the message that carries it, in the manner of MAVLink 2 message signing
# (tvc_runtime.authentication): HMAC-SHA256 under the sender's key over the message type's
# name and the message's CDR serialization with this tag zeroed (every other field, header
# stamp, frame_id, this sender and counter included), truncated to its first 16 bytes.
# An empty sender is an unsigned message: every receiver with authentication on rejects it.
string sender        # id of the signing node; its key is <key_dir>/<sender>.key
uint64 counter       # strictly increasing per sender: us of the sender's UTC wall clock, at least last + 1
uint8[16] tag        # truncated HMAC-SHA256
