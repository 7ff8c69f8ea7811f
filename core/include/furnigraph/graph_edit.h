// Edits of a furniture graph: what the workbench's graph editor and components table do (issue 7;
// thesis §5.2–5.3). Every edit checks its arguments and throws InputError("graph", ...) on a bad one,
// leaving the graph unchanged. Structural edits (types, edges, opposite pairs, the main node, the
// front, removing and merging nodes) recompute the quadrant subgraphs and the area weights
// (updateSubgraphs); the weight and uncertainty edits change only what they name.
#pragma once

#include <Eigen/Core>

#include "furnigraph/graph.h"

namespace fg {

/// Sets a node's type. A main node must stay horizontal: changing its type moves the main mark
/// to the largest remaining H node.
void setNodeType(FurnitureGraph& g, int id, ComponentType type);
/// Makes `id` (a horizontal node) the main node.
void setMainNode(FurnitureGraph& g, int id);
void setNodeLabel(FurnitureGraph& g, int id, const std::string& label);
/// Adds the edge a–b if absent, removes it if present; returns whether it is there afterwards.
bool toggleEdge(FurnitureGraph& g, int a, int b);
/// Marks a–b (two V nodes) as an opposite pair if unmarked, unmarks it otherwise (§5.2.2, Fig. 5.4).
bool toggleOpposite(FurnitureGraph& g, int a, int b);
/// The xy direction the front faces (normalised; must not be zero).
void setFront(FurnitureGraph& g, const Eigen::Vector2f& front);
/// Removes a node with its edges and opposite pairs; the others are renumbered 0..n-2 in order.
/// The main node cannot be removed while another H node could not take its place (a graph needs one).
void removeNode(FurnitureGraph& g, int id);
/// Merges node b into node a (one component cut in two): points-weighted centre and height,
/// pooled height_std, summed area and points, the union of their boxes, edges and opposite pairs
/// of both; b's id is freed and the nodes renumbered. Returns the merged node's new id.
int mergeNodes(FurnitureGraph& g, int a, int b);
/// ε of one node (every value finite and >= 0).
void setUncertainty(FurnitureGraph& g, int id, const Features& eps);
/// Table 5.1 row of one type (every value finite and >= 0).
void setFeatureWeights(FurnitureGraph& g, ComponentType type, const FeatureWeights& w);
/// Sets the weight of `node` in subgraph `subgraph` (-1: the whole graph) to `w` in [0, 1] and
/// scales the others so that the weights still sum to 1 (§5.3.3).
void setNodeWeight(FurnitureGraph& g, int subgraph, int node, float w);

}  // namespace fg
