#!/bin/sh
# Seeds and dictionaries for the fuzz targets, from real inputs the project produces:
#   build/fuzz/seeds/<target>/   seeds (seed-corpus writes the encoder/writer-made ones)
#   build/fuzz/dict/<target>.dict  libFuzzer dictionaries
# EGM messages also come from the libprotobuf peer (protoc --encode of tests/proto/egm.proto),
# tables, a public key and a table signature from parry-table, cell configs from board/*/cell.toml and
# tests/cells/, the ZED calibration from board/sim.
# Usage: tests/fuzz/make-corpus.sh BUILD_DIR   (run from the repository root)
set -eu
build=${1:-build}
seeds=$build/fuzz/seeds
dicts=$build/fuzz/dict
rm -rf "$seeds" "$dicts"
mkdir -p "$seeds" "$dicts"
"$build/fuzz/seed-corpus" "$seeds" >/dev/null

encode() {  # target, message type, seed name; text-format message on stdin
    mkdir -p "$seeds/$1"
    protoc --proto_path=tests/proto --encode="abb.egm.$2" tests/proto/egm.proto >"$seeds/$1/$3"
}
encode egm_robot EgmRobot protobuf-full <<'MSG'
header { seqno: 4294967295 tm: 1000 mtype: MSGTYPE_DATA }
feedBack { joints { joints: [0, 1.5, -2.5, 3, 4, 5] } cartesian { pos { x: 1 y: 2 z: 3 } orient { u0: 1 u1: 0 u2: 0 u3: 0 } }
           externalJoints { joints: [7] } time { sec: 123 usec: 456 } timeStamp { sec: 1 nsec: 2 } }
planned { joints { joints: [0, 0, 0, 0, 0, 0] } time { sec: 123 usec: 460 } }
motorState { state: MOTORS_ON } mciState { state: MCI_RUNNING } mciConvergenceMet: true
testSignals { signals: [1, 2, 3] } rapidExecState { state: RAPID_RUNNING }
measuredForce { fcActive: false force: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6] } utilizationRate: 37.5 moveIndex: 9
CollisionInfo { collsionTriggered: true collDetQuota: [0.5, 0.25] } RAPIDfromRobot { digVal: true dnum: [1, 2] }
torqueRef { joints: [1, 2, 3, 4, 5, 6] }
MSG
encode egm_robot EgmRobot protobuf-stopped <<'MSG'
header { seqno: 1 tm: 2 mtype: MSGTYPE_DATA } feedBack { joints { joints: [0, 0, 0, 0, 0, 0] } time { sec: 1 usec: 2 } }
motorState { state: MOTORS_OFF } mciState { state: MCI_STOPPED } rapidExecState { state: RAPID_STOPPED }
MSG
encode egm_sensor EgmSensor protobuf-full <<'MSG'
header { seqno: 3 tm: 12 mtype: MSGTYPE_CORRECTION }
planned { joints { joints: [1, 2, 3, 4, 5, 6] } externalJoints { joints: [9] } }
speedRef { joints { joints: [0, 0, 0, 0, 0, 0] } externalJoints { joints: [0] } }
RAPIDtoRobot { digVal: true dnum: [4] }
MSG

mkdir -p "$seeds/table"
# Without INSAT: the file format is the same, the build 10x quicker.
"$build/parry-table" build tests/cells/tiny.toml -o "$build/fuzz/tiny.parry" --insat off >/dev/null
# The table target's seed is the tiny cell shrunk (small domes and protected object: 64 tunnels,
# about 60 KB): libFuzzer cuts every input to -max_len (1 MB unless a seed is larger), and the tiny
# cell's 1.6 MB table, cut, died at the size check, every mutation of it too.
sed -e 's/^inner_half = .*/inner_half = [0.15, 0.15, 0.15]/' -e 's/^outer_half = .*/outer_half = [0.50, 0.50, 0.50]/' \
    -e 's/^half = .*/half = [0.10, 0.10, 0.10]/' -e "s|^urdf = .*|urdf = \"$(pwd)/board/robots/irb1600_6_12.urdf\"|" \
    tests/cells/tiny.toml >"$build/fuzz/micro.toml"
"$build/parry-table" build "$build/fuzz/micro.toml" -o "$build/fuzz/micro.parry" --insat off >/dev/null
# The first byte (table_fuzz.cpp): bit 0 recomputes the CRCs after a mutation, bit 1 allows a shard.
for flags in 0 1 3; do { printf "\\$flags"; cat "$build/fuzz/micro.parry"; } >"$seeds/table/micro-$flags"; done
rm -f "$build/fuzz/micro.toml" "$build/fuzz/micro.parry"

mkdir -p "$seeds/table_signature"
# parry-table's own key pair and its signature of that table: the public key and the .sig line a box reads.
rm -rf "$build/fuzz/keys"
"$build/parry-table" keygen --out "$build/fuzz/keys" >/dev/null
"$build/parry-table" sign "$build/fuzz/tiny.parry" --key "$build/fuzz/keys/table-signing.key.pem" >/dev/null
cp "$build/fuzz/keys/table-signing.pub.pem" "$seeds/table_signature/public-key"
cp "$build/fuzz/tiny.parry.sig" "$seeds/table_signature/signature"
rm -rf "$build/fuzz/keys" "$build/fuzz/tiny.parry" "$build/fuzz/tiny.parry.sig"

mkdir -p "$seeds/cell_config"
for f in board/*/cell.toml tests/cells/*.toml; do
    cp "$f" "$seeds/cell_config/$(echo "$f" | tr / _)"
done
for pick in 1 2 3 4; do  # the first byte picks the loader: 1..4 = the ZED file at each size
    { printf "\\$pick"; cat board/sim/zed2i-sim.conf; } >"$seeds/stereo_calibration/zed-$pick"
done

cp tests/fuzz/egm.dict "$dicts/egm_robot.dict"
cp tests/fuzz/egm.dict "$dicts/egm_sensor.dict"
# TOML: every quoted word of the parsers (key, section and choice names) and the TOML syntax.
toml_dict() {  # header, dict
    { grep -o '"[A-Za-z_][A-Za-z0-9_.+-]*"' "$1" | sort -u
      printf '%s\n' '"["' '"]"' '"[["' '"]]"' '"="' '"\\""' '"true"' '"false"' '"1e309"' '"-0.0"' '"nan"' '"inf"' \
          '"0x7fffffffffffffff"' '"9223372036854775808"' '","' '"\\n"' '"#"' '"{"' '"}"'
    } >"$2"
}
toml_dict include/parry/cell_config_toml.hpp "$dicts/cell_config.dict"
toml_dict include/parry/hand_eye_file.hpp "$dicts/hand_eye.dict"
{ grep -o '"[A-Za-z_][A-Za-z0-9_]*"' include/parry/stereo_calibration.hpp | sort -u
  printf '%s\n' '"%YAML:1.0"' '"!!opencv-matrix"' '"data: ["' '"]"' '"1e39"' '"1e309"' '"\\n"' ; } >"$dicts/stereo_calibration.dict"
printf '%s\n' '"-----BEGIN PUBLIC KEY-----"' '"-----END PUBLIC KEY-----"' '"-----BEGIN PRIVATE KEY-----"' \
    '"-----BEGIN RSA PUBLIC KEY-----"' '"ed25519 "' '"MCowBQYDK2VwAyEA"' '"\x0a"' >"$dicts/table_signature.dict"
echo "fuzz seeds: $(find "$seeds" -type f | wc -l) files in $seeds"
