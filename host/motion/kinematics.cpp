#include "kinematics.hpp"

#include <glm/gtc/matrix_transform.hpp>
#include <glm/mat4x4.hpp>

namespace pe::motion {

std::vector<glm::vec3> joint_positions(const Clip& clip, std::uint32_t row) {
    std::vector<glm::mat4> world(clip.joints.size());
    std::vector<glm::vec3> positions(clip.joints.size());
    std::uint32_t column = 0;
    for (std::size_t j = 0; j < clip.joints.size(); ++j) {
        const Joint& joint = clip.joints[j];
        glm::vec3 translation = joint.offset;
        glm::mat4 rotation(1.0f);
        for (Channel channel : joint.channels) {
            const float value = clip.value(row, column++);
            switch (channel) {
                case Channel::Xposition: translation.x = value; break;
                case Channel::Yposition: translation.y = value; break;
                case Channel::Zposition: translation.z = value; break;
                case Channel::Xrotation: rotation = glm::rotate(rotation, glm::radians(value), {1, 0, 0}); break;
                case Channel::Yrotation: rotation = glm::rotate(rotation, glm::radians(value), {0, 1, 0}); break;
                case Channel::Zrotation: rotation = glm::rotate(rotation, glm::radians(value), {0, 0, 1}); break;
            }
        }
        const glm::mat4 local = glm::translate(glm::mat4(1.0f), translation) * rotation;
        world[j] = joint.parent < 0 ? local : world[std::size_t(joint.parent)] * local;
        positions[j] = glm::vec3(world[j][3]);
    }
    return positions;
}

}  // namespace pe::motion
