// Model: element arrays, materials, bonds, sets, fibers, quantities.
#include "myodem/model.h"

#include <ode/ode.h>

#include <cmath>
#include <mutex>

#include "myodem/error.h"
#include "ode_bridge.h"

namespace myodem {

void ensure_ode_initialised() {
  static std::once_flag once;
  std::call_once(once, [] { dInitODE2(0); });
}

Model::Model() { ensure_ode_initialised(); }
Model::~Model() = default;

std::uint8_t Model::material(const std::string& name, double density) {
  for (std::size_t i = 0; i < materials_.size(); ++i) {
    if (materials_[i].name != name) continue;
    if (materials_[i].density != density)
      throw Error("material '" + name + "' defined twice with densities " +
                  std::to_string(materials_[i].density) + " and " +
                  std::to_string(density) + " kg/m^3");
    return static_cast<std::uint8_t>(i);
  }
  if (!(density > 0.0))
    throw Error("material '" + name + "': density must be > 0");
  if (materials_.size() >= 255) throw Error("too many materials (255 at most)");
  materials_.push_back({name, density});
  return static_cast<std::uint8_t>(materials_.size() - 1);
}

Index Model::add_sphere(double x, double y, double z, double radius,
                        std::uint8_t material_id) {
  if (material_id >= materials_.size())
    throw Error("add_sphere: unknown material id " + std::to_string(material_id));
  if (!(radius > 0.0)) throw Error("add_sphere: radius must be > 0");
  // sphere mass and inertia from ODE
  dMass m;
  dMassSetSphere(&m, materials_[material_id].density, radius);
  State& s = state_;
  s.px.push_back(x);
  s.py.push_back(y);
  s.pz.push_back(z);
  s.x0.push_back(x);
  s.y0.push_back(y);
  s.z0.push_back(z);
  s.vx.push_back(0.0);
  s.vy.push_back(0.0);
  s.vz.push_back(0.0);
  s.fx.push_back(0.0);
  s.fy.push_back(0.0);
  s.fz.push_back(0.0);
  s.radius.push_back(radius);
  s.mass.push_back(m.mass);
  s.inv_mass.push_back(1.0 / m.mass);
  s.inertia.push_back(m.I[0]);
  s.material.push_back(material_id);
  s.prescribed.push_back(0);
  return static_cast<Index>(s.px.size() - 1);
}

BondFamily& Model::bond_family(const std::string& name) {
  for (auto& f : families_)
    if (f->name == name) return *f;
  families_.push_back(std::make_unique<BondFamily>());
  families_.back()->name = name;
  return *families_.back();
}

Index Model::add_bond(const std::string& family, Index a, Index b) {
  const std::size_t n = state_.size();
  if (a >= n || b >= n || a == b)
    throw Error("add_bond: bad element pair (" + std::to_string(a) + ", " +
                std::to_string(b) + ") in family '" + family + "'");
  BondFamily& f = bond_family(family);
  const double dx = state_.px[b] - state_.px[a];
  const double dy = state_.py[b] - state_.py[a];
  const double dz = state_.pz[b] - state_.pz[a];
  const double l0 = std::sqrt(dx * dx + dy * dy + dz * dz);
  if (!(l0 > 0.0))
    throw Error("add_bond: elements " + std::to_string(a) + " and " +
                std::to_string(b) + " are at the same place");
  f.first.push_back(a);
  f.second.push_back(b);
  f.rest_length.push_back(l0);
  return static_cast<Index>(f.size() - 1);
}

bool Model::has_bond_family(const std::string& name) const {
  for (const auto& f : families_)
    if (f->name == name) return true;
  return false;
}

const BondFamily& Model::find_bond_family(const std::string& name) const {
  for (const auto& f : families_)
    if (f->name == name) return *f;
  throw Error("no bond family '" + name + "'" +
              did_you_mean(name, bond_family_names()));
}

std::vector<std::string> Model::bond_family_names() const {
  std::vector<std::string> names;
  for (const auto& f : families_) names.push_back(f->name);
  return names;
}

void Model::define_set(const std::string& name, std::vector<Index> elements) {
  if (sets_.count(name)) throw Error("set '" + name + "' is defined twice");
  for (Index i : elements)
    if (i >= state_.size())
      throw Error("set '" + name + "': element " + std::to_string(i) +
                  " does not exist");
  sets_[name] = std::move(elements);
}

void Model::append_to_set(const std::string& name, Index element) {
  if (element >= state_.size())
    throw Error("set '" + name + "': element " + std::to_string(element) +
                " does not exist");
  sets_[name].push_back(element);
}

bool Model::has_set(const std::string& name) const { return sets_.count(name) > 0; }

const std::vector<Index>& Model::set(const std::string& name) const {
  auto it = sets_.find(name);
  if (it == sets_.end())
    throw Error("no set '" + name + "'" + did_you_mean(name, set_names()));
  return it->second;
}

std::vector<std::string> Model::set_names() const {
  std::vector<std::string> names;
  for (const auto& [name, _] : sets_) names.push_back(name);
  return names;
}

void Model::add_fiber(std::vector<Index> chain) {
  for (Index i : chain)
    if (i >= state_.size()) throw Error("add_fiber: element does not exist");
  fibers_.push_back(std::move(chain));
}

void Model::publish(Quantity quantity) {
  for (auto& q : quantities_)
    if (q.name == quantity.name)
      throw Error("quantity '" + quantity.name + "' is published twice");
  quantities_.push_back(std::move(quantity));
}

bool Model::has_quantity(const std::string& name) const {
  for (const auto& q : quantities_)
    if (q.name == name) return true;
  return false;
}

const Quantity& Model::quantity(const std::string& name) const {
  for (const auto& q : quantities_)
    if (q.name == name) return q;
  throw Error("no quantity '" + name + "'" + did_you_mean(name, quantity_names()));
}

std::vector<std::string> Model::quantity_names() const {
  std::vector<std::string> names;
  for (const auto& q : quantities_) names.push_back(q.name);
  return names;
}

void Model::add_elastic_energy(std::function<double()> energy) {
  elastic_terms_.push_back(std::move(energy));
}

double Model::elastic_energy() const {
  double e = 0.0;
  for (const auto& term : elastic_terms_) e += term();
  return e;
}

double Model::kinetic_energy() const {
  const State& s = state_;
  double e = 0.0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s.prescribed[i]) continue;
    e += s.mass[i] * (s.vx[i] * s.vx[i] + s.vy[i] * s.vy[i] + s.vz[i] * s.vz[i]);
  }
  return 0.5 * e;
}

}  // namespace myodem
