function tsfuzzy_peer(infile, outfile)
% TSFUZZY_PEER  Pose tsfuzzy's global LMI conditions in YALMIP and solve them with SeDuMi.
%
%   tsfuzzy_peer(INFILE, OUTFILE) reads the problems that benchmarks/peer_yalmip.py
%   exported to INFILE (a MAT file with a cell array "problems"), poses each one in
%   YALMIP exactly as tsfuzzy poses it, solves it with SeDuMi, and writes the answers
%   to OUTFILE (MAT, -v7): the decision variables, the dual multiplier of every block
%   constraint (in the order of tsfuzzy.evaluate_blocks) and the times.
%
%   A problem is a struct with fields
%     method    'quadratic', 'nullsum', 'global-noL' or 'global'
%     A, B      n x n x r and n x m x r local models
%     alpha     the scalar of Theorem 1 (FLF methods)
%     vertices  p x r vertices of the derivative polytope ('global', 'global-noL')
%     phi       r x 1 derivative bounds ('nullsum')
%
%   Every problem is the bounded form tsfuzzy solves (tsfuzzy/_solve/formulation.py):
%   minimise t subject to every block G_k <= t I and every decision entry in [-1, 1].
%   The blocks follow tsfuzzy/lmis.py line by line (quadratic_blocks, nullsum_blocks,
%   global_blocks): the same variables, the same blocks, in the same order. Nothing
%   here decides a verdict: YALMIP's problem code is only quoted, and peer_yalmip.py
%   certifies the returned numbers with tsfuzzy's numpy checks (feasible: the blocks
%   re-evaluated at the variables; infeasible: a Farkas check of the multipliers).
%
%   Times per problem: pose_s (sdpvar and constraint objects, this file), yalmip_s
%   (YALMIP's own work inside optimize: its diagnostic yalmiptime), sedumi_s (the
%   SeDuMi call, YALMIP's solvertime) and total_s (all of it, wall clock).

  ops = sdpsettings('solver', 'sedumi', 'verbose', 0, 'cachesolvers', 1);
  % one small solve first, so that YALMIP's one-time solver detection is not timed
  tic;
  w = sdpvar(2, 2);
  optimize([w >= eye(2)], trace(w), ops);
  warmup_s = toc;
  yalmip('clear');

  data = load(infile);
  problems = data.problems;
  results = cell(1, numel(problems));
  for q = 1:numel(problems)
    results{q} = solve_one(problems{q}, ops);
    yalmip('clear');
  end
  save('-v7', outfile, 'results', 'warmup_s');
end


function out = solve_one(p, ops)
  t_all = tic;
  method = p.method;
  A = p.A;
  B = p.B;
  n = size(A, 1);
  m = size(B, 2);
  r = size(A, 3);

  t_pose = tic;
  t = sdpvar(1, 1);
  switch method
    case 'quadratic'
      X = sdpvar(n, n);                 % symmetric
      M = cell(1, r);
      for j = 1:r
        M{j} = sdpvar(m, n, 'full');
      end
      blocks = quadratic_blocks(X, M, A, B);
      vars = {X, M{:}};
    case {'global', 'global-noL', 'nullsum'}
      T = cell(1, r);
      S = cell(1, r);
      for k = 1:r
        T{k} = sdpvar(n, n);            % symmetric
      end
      R = sdpvar(n, n, 'full');
      for j = 1:r
        S{j} = sdpvar(m, n, 'full');
      end
      vars = {T{:}, R, S{:}};
      if strcmp(method, 'nullsum')
        Y = sdpvar(n, n);
        vars{end + 1} = Y;
        blocks = nullsum_blocks(T, R, S, Y, A, B, p.alpha, p.phi(:));
      else
        U = {};
        if strcmp(method, 'global')
          U = cell(1, r);
          for k = 1:r
            U{k} = sdpvar(m, n, 'full');
          end
          vars = [vars, U];
        end
        blocks = global_blocks(T, R, S, U, A, B, p.alpha, p.vertices);
      end
    otherwise
      error('tsfuzzy_peer: unknown method %s', method);
  end
  F = [];
  for k = 1:numel(blocks)
    G = blocks{k};
    F = [F, G <= t * eye(size(G, 1))];
  end
  entries = [];
  for k = 1:numel(vars)
    entries = [entries; vars{k}(:)];
  end
  box = [-1 <= entries <= 1];
  pose_s = toc(t_pose);

  diag = optimize([F, box], t, ops);
  out.pose_s = pose_s;
  out.yalmip_s = diag.yalmiptime;
  out.sedumi_s = diag.solvertime;
  out.problem = diag.problem;
  out.info = diag.info;
  out.t = value(t);
  out.blocks = numel(blocks);
  out.duals = cell(1, numel(blocks));
  for k = 1:numel(blocks)
    out.duals{k} = dual(F(k));
  end
  out.vars = struct();
  switch method
    case 'quadratic'
      out.vars.X = value(X);
      out.vars.M = stack(M, m, n);
    otherwise
      out.vars.T = stack(T, n, n);
      out.vars.R = value(R);
      out.vars.S = stack(S, m, n);
      if strcmp(method, 'nullsum')
        out.vars.Y = value(Y);
      elseif strcmp(method, 'global')
        out.vars.U = stack(U, m, n);
      end
  end
  out.total_s = toc(t_all);
end


function Z = stack(V, rows, cols)
% r matrices as one rows x cols x r array
  Z = zeros(rows, cols, numel(V));
  for k = 1:numel(V)
    Z(:, :, k) = value(V{k});
  end
end


function H = he(X)
  H = X + X';
end


function blocks = quadratic_blocks(X, M, A, B)
% tsfuzzy.lmis.quadratic_blocks: X > 0, N_ii < 0, N_ij + N_ji < 0 (i < j),
% N_ij = He(A_i X + B_i M_j).
  r = size(A, 3);
  blocks = {-X};
  for i = 1:r
    blocks{end + 1} = he(A(:, :, i) * X + B(:, :, i) * M{i});
    for j = i + 1:r
      blocks{end + 1} = he(A(:, :, i) * X + B(:, :, i) * M{j}) ...
                        + he(A(:, :, j) * X + B(:, :, j) * M{i});
    end
  end
end


function G = flf_pair(T, R, S, A, B, alpha, i, j, T_dot, BU)
% tsfuzzy.lmis._flf_pair: M_ij for a given T(hdot) and B_i U(hdot) (0 if none).
  W = A(:, :, i) * R + B(:, :, i) * S{j};
  top = T_dot + he(W) + he(BU);
  low = T{i} - R' + alpha * W + alpha * BU;
  G = [top, low'; low, -alpha * he(R)];
end


function blocks = global_blocks(T, R, S, U, A, B, alpha, vertices)
% tsfuzzy.lmis.global_blocks (Theorem 2): T_i > 0; for every vertex v of the
% derivative polytope, M_iiv < 0 and M_ijv + M_jiv < 0 (i < j).
  r = size(A, 3);
  n = size(A, 1);
  blocks = cell(1, r);
  for i = 1:r
    blocks{i} = -T{i};
  end
  for ell = 1:size(vertices, 1)
    v = vertices(ell, :);
    T_dot = zeros(n);
    for k = 1:r
      if v(k) ~= 0
        T_dot = T_dot + v(k) * T{k};
      end
    end
    BU = cell(1, r);
    for i = 1:r
      BU{i} = zeros(n);
      if ~isempty(U)
        for k = 1:r
          if v(k) ~= 0
            BU{i} = BU{i} + v(k) * (B(:, :, i) * U{k});
          end
        end
      end
    end
    for i = 1:r
      blocks{end + 1} = flf_pair(T, R, S, A, B, alpha, i, i, T_dot, BU{i});
      for j = i + 1:r
        blocks{end + 1} = flf_pair(T, R, S, A, B, alpha, i, j, T_dot, BU{i}) ...
                          + flf_pair(T, R, S, A, B, alpha, j, i, T_dot, BU{j});
      end
    end
  end
end


function blocks = nullsum_blocks(T, R, S, Y, A, B, alpha, phi)
% tsfuzzy.lmis.nullsum_blocks (Mozelli et al., 2009): T_i > 0, T_k + Y >= 0, and
% M_ii < 0, M_ij + M_ji < 0 with T(hdot) bounded by sum_k phi_k (T_k + Y).
  r = size(A, 3);
  n = size(A, 1);
  blocks = cell(1, 2 * r);
  bound = zeros(n);
  for k = 1:r
    blocks{k} = -T{k};
    blocks{r + k} = -(T{k} + Y);
    bound = bound + phi(k) * (T{k} + Y);
  end
  zero = zeros(n);
  for i = 1:r
    blocks{end + 1} = flf_pair(T, R, S, A, B, alpha, i, i, bound, zero);
    for j = i + 1:r
      blocks{end + 1} = flf_pair(T, R, S, A, B, alpha, i, j, bound, zero) ...
                        + flf_pair(T, R, S, A, B, alpha, j, i, bound, zero);
    end
  end
end
