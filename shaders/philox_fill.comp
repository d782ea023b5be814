#version 450
// Writes Philox4x32-10 blocks for counters (first + i, stream_a, stream_b, stream_c): lets tests compare the
// device's generator with the known answers and with the CPU word for word.
#extension GL_GOOGLE_include_directive : require
#include "dispatch.h"
#include "philox.h"

layout(local_size_x = SLOT_WORKGROUP_SIZE) in;
layout(std430, binding = 0) writeonly buffer Words { uvec4 words[]; };
layout(push_constant) uniform Push { PhiloxPush push; };

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= push.blocks) return;
    words[i] = philox4x32_10(uvec4(push.first + i, push.stream_a, push.stream_b, push.stream_c), uvec2(push.key_low, push.key_high));
}
