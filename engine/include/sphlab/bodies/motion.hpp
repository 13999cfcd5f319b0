// Prescribed rigid-body motion of boundary particles: x(t) = c + d(t) + R(t) (x0 - c).
#pragma once

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "sphlab/core/types.hpp"

namespace sphlab {

enum class MotionType { fixed, constant_velocity, oscillation, rotation, tabulated };

// In 2-D the plane is (x, z) and a positive angle turns +x towards +z.
template <int Dim>
using AngularVelocity = std::conditional_t<Dim == 2, Real, Vec<3>>;

template <int Dim>
struct Pose {
    Vec<Dim> displacement = Vec<Dim>::Zero();               // d(t)
    Vec<Dim> velocity = Vec<Dim>::Zero();                   // d'(t)
    Eigen::Matrix<Real, Dim, Dim> rotation = Eigen::Matrix<Real, Dim, Dim>::Identity();  // R(t)
    Vec<3> angular_velocity = Vec<3>::Zero();  // rad/s; in 2-D only the out-of-plane component [1] is used

    // Velocity of a material point currently at relative position r = x - c - d.
    Vec<Dim> point_velocity(const Vec<Dim>& r) const {
        if constexpr (Dim == 2) {
            const Real w = angular_velocity[1];
            return velocity + w * Vec<2>(-r[1], r[0]);
        } else {
            return velocity + angular_velocity.cross(r);
        }
    }
};

template <int Dim>
struct Motion {
    MotionType type = MotionType::fixed;
    Vec<Dim> centre = Vec<Dim>::Zero();      // rotation centre and moment reference at t = 0
    Vec<Dim> velocity = Vec<Dim>::Zero();    // constant_velocity (m/s)
    Vec<Dim> amplitude = Vec<Dim>::Zero();   // oscillation: d(t) = a (sin(w t + phi) - sin(phi))
    Real angular_frequency = 0.0;            // oscillation (rad/s)
    Real phase = 0.0;                        // oscillation (rad)
    Vec<3> axis = Vec<3>(0.0, 1.0, 0.0);     // rotation axis (unit), 3-D; 2-D rotates in the (x, z) plane
    Real rotation_rate = 0.0;                // rotation (rad/s), angle = rate * t
    std::vector<Real> table_time;            // tabulated: times (s), increasing
    std::vector<Vec<Dim>> table_displacement;  // tabulated: d at those times (m)
    std::vector<Real> table_angle;           // tabulated: rotation angle about axis (rad), optional

    void validate() const {
        if (type == MotionType::tabulated) {
            if (table_time.size() < 2 || table_displacement.size() != table_time.size())
                throw std::invalid_argument("tabulated motion needs >= 2 times and one displacement per time");
            if (!table_angle.empty() && table_angle.size() != table_time.size())
                throw std::invalid_argument("tabulated motion: angles must be empty or one per time");
            for (std::size_t k = 1; k < table_time.size(); ++k)
                if (!(table_time[k] > table_time[k - 1]))
                    throw std::invalid_argument("tabulated motion: times must be strictly increasing");
        }
    }

    Pose<Dim> pose(Real t) const {
        Pose<Dim> p;
        switch (type) {
            case MotionType::fixed: break;
            case MotionType::constant_velocity:
                p.displacement = velocity * t;
                p.velocity = velocity;
                break;
            case MotionType::oscillation:
                p.displacement = amplitude * (std::sin(angular_frequency * t + phase) - std::sin(phase));
                p.velocity = amplitude * (angular_frequency * std::cos(angular_frequency * t + phase));
                break;
            case MotionType::rotation: set_rotation(p, rotation_rate * t, rotation_rate); break;
            case MotionType::tabulated: tabulated_pose(t, p); break;
        }
        return p;
    }

private:
    void set_rotation(Pose<Dim>& p, Real angle, Real rate) const {
        if constexpr (Dim == 2) {
            const Real c = std::cos(angle), s = std::sin(angle);
            p.rotation << c, -s, s, c;
            p.angular_velocity = Vec<3>(0.0, rate, 0.0);
        } else {
            p.rotation = Eigen::AngleAxis<Real>(angle, axis.normalized()).toRotationMatrix();
            p.angular_velocity = rate * axis.normalized();
        }
    }

    // Linear interpolation; held at the end values outside the table.
    void tabulated_pose(Real t, Pose<Dim>& p) const {
        const auto& T = table_time;
        if (t <= T.front() || t >= T.back()) {
            const std::size_t k = t <= T.front() ? 0 : T.size() - 1;
            p.displacement = table_displacement[k];
            if (!table_angle.empty()) set_rotation(p, table_angle[k], 0.0);
            return;
        }
        const std::size_t k = static_cast<std::size_t>(std::upper_bound(T.begin(), T.end(), t) - T.begin()) - 1;
        const Real span = T[k + 1] - T[k], w = (t - T[k]) / span;
        p.displacement = (1.0 - w) * table_displacement[k] + w * table_displacement[k + 1];
        p.velocity = (table_displacement[k + 1] - table_displacement[k]) / span;
        if (!table_angle.empty()) {
            const Real angle = (1.0 - w) * table_angle[k] + w * table_angle[k + 1];
            set_rotation(p, angle, (table_angle[k + 1] - table_angle[k]) / span);
        }
    }
};

}  // namespace sphlab
